"""Benchmark: 20 x 20 span x speed DAF contour, 200 roughness samples per cell (Model-1).

Runs the batched study (the samples of a cell on the VBI batch axis, the same road samples in
every cell) three ways in one run: serially, with ``--jobs 2`` (two joblib worker processes)
and on a 2-worker Dask ``LocalCluster`` (``--scheduler``), checking that the three give the
same numbers; and, as the reference, the per-sample loop (one VBI passage per sample) on a
few cells, extrapolated to the whole grid. Prints wall and CPU time of each. Target: the
batched contour in < 2 minutes on 2 cores.

    python benchmarks/daf_span_speed_contour.py [--samples 200] [--n 20] [--loop-cells 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fe_update.daf.studies import run_cell, span_speed
from fe_update.daf.study_file import parse_study

MODEL1 = {"type": "model1", "speed_kmh": 60.0, "axle_spacing_m": 4.27, "front_sprung_mass_kg": 7000.0,
              "front_unsprung_mass_kg": 1500.0, "front_suspension_N_m": 2.47e6,
              "front_suspension_damping_Ns_m": 3.0e4, "front_tyre_N_m": 3.74e6,
              "rear_sprung_mass_kg": 10735.0, "rear_unsprung_mass_kg": 1000.0,
              "rear_suspension_N_m": 4.23e6, "rear_suspension_damping_Ns_m": 4.0e4,
              "rear_tyre_N_m": 4.6e6}


def study(n: int, samples: int, jobs: int = 1):
    return parse_study({
        "study": {"type": "span_speed", "samples": samples, "seed": 1, "crawl_positions": 401,
                  "jobs": jobs},
        "bridge": {"span_m": 25.0, "EI_Nm2": 3.5e10, "mass_kg_m": 1.0e4, "modes": 4,
                   "damping_ratio": 0.02},
        "vehicle": MODEL1,
        "road": {"class": "B", "approach_m": 10.0, "band_cycles_m": [0.05, 1.5], "dx_m": 0.1},
        "solver": {"f_cap_hz": 30.0, "min_steps": 200},
        "grid": {"spans_m": list(np.linspace(15.0, 35.0, n)),
                 "speeds_kmh": list(np.linspace(40.0, 100.0, n))},
    })


def _timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def _three_ways(n: int, samples: int):
    """The study serially, with 2 joblib workers and on a 2-worker Dask LocalCluster."""
    from distributed import LocalCluster

    runs = {}
    runs["serial"] = _timed(lambda: span_speed(study(n, samples, 1)))
    runs["--jobs 2"] = _timed(lambda: span_speed(study(n, samples, 2)))
    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        start = time.perf_counter() - t0
        runs["Dask LocalCluster (2 workers)"] = _timed(
            lambda: span_speed(study(n, samples, 1), scheduler=cluster.scheduler_address))
    return runs, start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--loop-cells", type=int, default=3)
    a = ap.parse_args(argv)
    cells = a.n * a.n
    runs, start = _three_ways(a.n, a.samples)
    tables = [r[0].table.select_dtypes("number").to_numpy() for r in runs.values()]
    same = all(np.array_equal(tables[0], t) for t in tables[1:])
    for label, (result, wall, cpu) in runs.items():
        print(f"{label:30s}: {cells} cells x {a.samples} samples in {wall:6.1f} s wall, "
              f"{cpu:6.1f} s CPU in this process ({cells * a.samples / wall:.0f} samples/s)")
    print(f"  LocalCluster start-up {start:.1f} s (not included); identical numbers in the "
          f"three runs: {same}; DAF mean range {runs['serial'][0].table.daf_mean.min():.3f}-"
          f"{runs['serial'][0].table.daf_mean.max():.3f}")
    t_batch = runs["serial"][1]

    one = study(a.n, 1)
    s = study(a.n, a.samples)
    picks = [(s.grid.spans_m[i], s.grid.speeds_kmh[j])
             for i, j in zip(np.linspace(0, a.n - 1, a.loop_cells).astype(int),
                             np.linspace(a.n - 1, 0, a.loop_cells).astype(int))]
    rng = np.random.default_rng(2)
    c0 = time.process_time()
    t0 = time.perf_counter()
    for span, speed in picks:
        for _ in range(a.samples):
            run_cell(one, rng, span_m=span, speed_kmh=speed)
    t_loop = time.perf_counter() - t0
    c_loop = time.process_time() - c0
    per_cell = t_loop / len(picks)
    print(f"per-sample loop (reference, 1 process): {len(picks)} cells x {a.samples} samples in "
          f"{t_loop:.1f} s -> {per_cell:.2f} s/cell, extrapolated {per_cell * cells:.0f} s "
          f"for the grid ({a.samples / per_cell:.0f} samples/s); CPU {c_loop / len(picks):.2f} "
          f"s/cell (wall/CPU {t_loop / c_loop:.1f}: > 1 means the cores are shared)")
    full = t_batch / cells * 400
    print(f"speed-up batched (serial) vs per-sample loop: {per_cell * cells / t_batch:.1f}x; "
          f"batched {t_batch / cells:.2f} s/cell -> 20 x 20 grid {full:.0f} s (target < 120 s: "
          f"{'met' if full < 120 else 'NOT met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
