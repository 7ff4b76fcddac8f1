"""Benchmark: modal VBI solver vs direct integration of the full FE model, same case, same run.

One passage of the Model-3 truck of scenarios/model3_example_bridge.toml (smooth road, lane
1.2 m off the centreline, 60 km/h) over models/example_bridge.toml. Modal route: 20 modes with
the Rayleigh-implied damping ratio of each mode; direct route: Newmark on all FE DOFs with
Rayleigh damping (2 % at mode 1 and mode 20), sparse LU factorised once.
Target: the modal solver >= 100x faster with the same peak deflection within 2 %.
Run: python benchmarks/vbi_modal_vs_direct.py
"""

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.fe import modal_analysis
from fe_update.model import load_model
from fe_update.scenario import build_vehicle, load_scenario
from fe_update.vbi import modal_bridge_from_modes, smooth_road
from fe_update.vbi.direct_fe import direct_simulate, rayleigh_ratios
from fe_update.vbi.solver import VBIStepper

N_REPEAT = 7


def main():
    model = load_model(ROOT / "models" / "example_bridge.toml")
    scn = load_scenario(ROOT / "scenarios" / "model3_example_bridge.toml")
    vehicle = build_vehicle(scn.vehicle)
    speed, lane = scn.vehicle.speed_kmh / 3.6, scn.vehicle.lane_y_m
    stations = [[12.0, 1.2], [12.0, 0.0], [6.0, 1.2]]
    road = smooth_road(-30, 60)

    t0 = time.perf_counter()
    modes = modal_analysis(model, 20)
    t_modes = time.perf_counter() - t0
    zeta = (0.02, modes.frequencies_hz[0], modes.frequencies_hz[-1])
    bridge = modal_bridge_from_modes(modes, 0.0, 24.0)
    bridge = replace(bridge, damping_ratios=rayleigh_ratios(modes.frequencies_hz, *zeta))

    # best of N_REPEAT (the machine is shared and one modal run is only tens of ms, so a
    # single load spike would dominate); the stepper build (wheel-path shapes) is included
    t_modal, t_build = np.inf, np.inf
    for _ in range(N_REPEAT):
        t0 = time.perf_counter()
        stepper = VBIStepper(bridge, vehicle, road, speed, lane, 1, None, stations)
        t1 = time.perf_counter()
        modal = stepper.simulate()
        t2 = time.perf_counter()
        if t2 - t0 < t_modal:
            t_modal, t_build = t2 - t0, t1 - t0

    t0 = time.perf_counter()
    direct = direct_simulate(
        modes.bridge, vehicle, road, speed, stepper.time_s, stations, lane, 1, rayleigh=zeta
    )
    t_direct = time.perf_counter() - t0

    pm, pd = modal.disp_m[0].max(axis=0), direct.disp_m.max(axis=0)
    print(
        f"example bridge: {modes.bridge.n_dof} FE DOFs, 20 modes "
        f"(modal analysis {t_modes:.2f} s, not counted); {stepper.n_steps} steps, "
        f"dt = {stepper.dt_s:.2e} s, Model-3, {speed * 3.6:.0f} km/h"
    )
    for (x, y), a, b in zip(stations, pm, pd):
        print(
            f"  peak deflection at ({x:g}, {y:g}) m: modal {a * 1e3:.4f} mm, direct "
            f"{b * 1e3:.4f} mm, difference {100 * (a - b) / b:+.2f} %"
        )
    dc = np.max(np.abs(modal.contact_N[0] - direct.contact_N)) / vehicle.static_load_N.max()
    print(f"  max contact-force difference: {100 * dc:.2f} % of the largest static wheel load")
    print(
        f"  time: modal {t_modal:.3f} s (best of {N_REPEAT}; of which stepper build "
        f"{t_build:.3f} s), "
        f"direct {t_direct:.2f} s, speed-up {t_direct / t_modal:.0f}x (target >= 100x)"
    )


if __name__ == "__main__":
    main()
