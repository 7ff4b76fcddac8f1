"""Benchmark: one FE-bridge DAF cell of 200 Model-3 passages on the example bridge.

The calibrated example bridge of ``studies/fe_example_lanes.toml``
(``models/calibrated/example_bridge.updated.toml``, 20 FE modes with torsion), its Model-3 truck (roll on
the real deck) at 60 km/h in a lane 1.2 m off the centreline, class B roughness on independent
tracks, girder moments as the DAF channels. Ours: the cell as the study runs it (the 200 samples on
the VBI batch axis: the shared-vehicle linear map). Reference, same run: the per-passage loop
(one VBI passage per sample, n_batch = 1) on LOOP samples, extrapolated linearly to 200.
Prints wall and CPU times. Run: ``python benchmarks/daf_fe_cell.py [samples]``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.daf.cells import run_cell
from fe_update.daf.fe_bridge import fe_cell_bridge
from fe_update.daf.grid import study_context
from fe_update.daf.study_file import load_study
from fe_update.vbi.passage import passage_time_grid

LOOP = 10


def main(samples: int = 200) -> None:
    study = load_study(ROOT / "studies" / "fe_example_lanes.toml", samples=samples)
    t0 = time.perf_counter()
    ctx = study_context(study, ROOT / "studies")
    cb = fe_cell_bridge(ctx.fe, study)
    t_modes = time.perf_counter() - t0
    kw = {"lane_y_m": 1.2}
    t0, c0 = time.perf_counter(), time.process_time()
    cell = run_cell(study, ctx.bank, cell_bridge=cb, **kw)
    t_batch, c_batch = time.perf_counter() - t0, time.process_time() - c0
    one = load_study(ROOT / "studies" / "fe_example_lanes.toml", samples=1)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(LOOP):
        run_cell(one, np.random.default_rng(i), cell_bridge=cb, **kw)
    t_loop, c_loop = time.perf_counter() - t0, time.process_time() - c0
    per = t_loop / LOOP
    steps = passage_time_grid(cb.length_m, study.vehicle.axle_spacing_m, 60 / 3.6, cell.dt_s,
                              study.road.run_up_m()).size
    print(f"example bridge, {cb.bridge.n_modes} FE modes ({t_modes:.2f} s modal analysis and "
          f"girder moments), Model-3 at 60 km/h, lane +1.2 m, {samples} passages, "
          f"{steps} steps of {cell.dt_s:.3g} s")
    print(f"  batched cell (ours): {t_batch:7.2f} s wall, {c_batch:6.2f} s CPU; governing DAF "
          f"{cell.daf.mean:.3f} ± {cell.daf.se:.3f} (se)")
    print(f"  per-passage loop (reference): {LOOP} passages {t_loop:.2f} s wall, {c_loop:.2f} s "
          f"CPU -> extrapolated to {samples}: {per * samples:7.1f} s wall "
          f"({per * samples / t_batch:.1f}x the batched cell)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
