"""Benchmark: one whole-record VBI pass of a large batch of DIFFERENT vehicles (particles).

Case (what issue 11's identification on real records needs): the example bridge
(``models/example_bridge.toml``, 25 FE modes), Model-1 trucks at 60 km/h with 2000 parameter
sets drawn +-30 % around the nominal truck (sprung masses, suspension stiffnesses and
dampers), two sensors, a 200 Hz record integrated with 9 Newmark steps per sample (about 3000
steps), the sensor accelerations kept at every step.

- ours: ``ParticleBatch.accelerations`` (fe_update/vbi/particles.py: bridge in time blocks with
  level-3 BLAS, vehicles in their modal coordinates);
- reference, same run: the Woodbury step loop (``VBIStepper.simulate(method="steps")``, what
  a batched whole-record pass costs today), on the same 2000 members.

Prints both times (wall and CPU, best of two runs each) and the largest difference of the accelerations relative to
their largest value. Physical floor: N steps (n_modes + nv)^2 ~ 5e9 flops (~0.2 s).
Run: ``python benchmarks/vbi_particle_batch.py [n_particles]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.identify.vehicle_params import build_vehicles, nominal_vehicle
from fe_update.model import load_model
from fe_update.vbi.bridge import fe_bridge
from fe_update.vbi.particles import ParticleBatch
from fe_update.vbi.profile import measured_road
from fe_update.vbi.solver import VBIStepper
from fe_update.workbook import Profile

NAMES = ["front_sprung_mass_kg", "rear_sprung_mass_kg", "front_suspension_N_m",
         "rear_suspension_N_m", "front_suspension_damping_Ns_m", "rear_suspension_damping_Ns_m"]
FS, SUBSTEPS, MODES = 200.0, 9, 25


def timed(fn, repeats: int = 2):
    """(result, best wall s, best CPU s) over repeats runs (the machine is shared)."""
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return out, min(walls), min(cpus)


def main(n_particles: int = 2000) -> None:
    bridge = fe_bridge(load_model(ROOT / "models" / "example_bridge.toml"), MODES)
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    fixed = {k: v for k, v in nominal.items() if k not in NAMES}
    rng = np.random.default_rng(11)
    theta = np.array([nominal[n] for n in NAMES]) * rng.uniform(0.7, 1.3, (n_particles, 6))
    vehicles = build_vehicles(1, fixed, NAMES, theta)
    chain = np.arange(-10.0, 35.0, 0.5)
    elev = 6.0 * np.sin(2 * np.pi * chain / 3.1) + 4.0 * np.sin(2 * np.pi * chain / 1.7)
    road = measured_road(Profile(chainage_m=chain, elevation_mm=elev),
                         np.arange(-60.0, 84.0 + 0.025, 0.05))
    sensors = np.array([[12.0, -1.2], [6.0, -1.2]])
    stepper = VBIStepper(bridge, vehicles, road, 60.0 / 3.6, -1.5, 1, 1.0 / (FS * SUBSTEPS),
                         sensors)
    fast, t_fast, c_fast = timed(lambda: ParticleBatch(stepper.system).accelerations(1))
    _, t_every, c_every = timed(lambda: ParticleBatch(stepper.system).accelerations(SUBSTEPS))
    ref, t_ref, c_ref = timed(
        lambda: stepper.simulate(record_vehicle=False, method="steps").acc_m_s2)
    err = np.max(np.abs(fast - ref)) / np.max(np.abs(ref))
    n = bridge.n_modes + vehicles.n_dof
    flops = n_particles * stepper.n_steps * n**2
    print(f"example bridge, {bridge.n_modes} FE modes, Model-1 ({vehicles.n_dof} DOFs), "
          f"{n_particles} different vehicles, {stepper.n_steps} Newmark steps "
          f"(dt = {stepper.dt_s:.3g} s), 2 sensors at every step")
    print(f"  particle batch (ours): {t_fast:7.2f} s wall, {c_fast:7.2f} s CPU "
          f"(record samples only, every {SUBSTEPS}th step: {t_every:.2f} s wall, "
          f"{c_every:.2f} s CPU)")
    print(f"  step loop (reference): {t_ref:7.2f} s wall, {c_ref:7.2f} s CPU   "
          f"speed-up {t_ref / t_fast:5.1f}x wall, {c_ref / c_fast:5.1f}x CPU")
    print(f"  N steps n^2 = {flops:.2e} flops (~{flops / 25e9:.2f} s at 25 GFlop/s)")
    print(f"  max |ours - step loop| / max |step loop| = {err:.2e}")
    run_up(bridge, vehicles, road, sensors)


def run_up(bridge, vehicles, road, sensors, approach_m: float = 30.0) -> None:
    """The same batch with the identification's 30 m run-up before the entrance: the
    run-up levels advanced as the vehicles alone (ours) against the block loop over every
    level (the same code with that shortcut off), and the step loop, in the same run."""
    from fe_update.vbi import particles

    st = VBIStepper(bridge, vehicles, road, 60.0 / 3.6, -1.5, 1, 1.0 / (FS * SUBSTEPS),
                    sensors, approach_m)
    fast, t_fast, c_fast = timed(lambda: ParticleBatch(st.system).accelerations(SUBSTEPS))
    keep = particles._run_up_levels
    particles._run_up_levels = lambda phi, xi: 0
    try:
        full, t_full, c_full = timed(lambda: ParticleBatch(st.system).accelerations(SUBSTEPS))
    finally:
        particles._run_up_levels = keep
    ref, t_ref, c_ref = timed(
        lambda: st.simulate(record_vehicle=False, method="steps").acc_m_s2[:, ::SUBSTEPS], 1)
    on = int(np.argmax(np.any(st.system.passage.phi != 0, axis=(1, 2))))
    err = max(np.max(np.abs(fast - ref)), np.max(np.abs(full - ref))) / np.max(np.abs(ref))
    print(f"with a {approach_m:g} m run-up ({on} of {st.n_steps} steps before the entrance), "
          f"record samples only:")
    print(f"  particle batch, run-up as vehicles alone (ours): {t_fast:6.2f} s wall, "
          f"{c_fast:6.2f} s CPU")
    print(f"  particle batch, block loop over every level:      {t_full:6.2f} s wall, "
          f"{c_full:6.2f} s CPU   speed-up {c_full / c_fast:4.2f}x CPU")
    print(f"  step loop (reference):                            {t_ref:6.2f} s wall, "
          f"{c_ref:6.2f} s CPU; max difference / max |step loop| = {err:.2e}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
