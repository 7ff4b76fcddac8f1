#!/usr/bin/env python
"""Benchmark: one default identification (issue 11) beside today's method, same run, same record.

    python benchmarks/identify_default.py [--run R1] [--workbook W] [--truth T]

Case: the shipped example workbook (``field_data/example_bridge.xlsx``: truck runs made by the
independent generator, :mod:`fe_update.examples.independent_runs`), the TRUE bridge (the truth
file's changes on ``models/example_bridge.toml``, the model file's own mesh), Model-1.

- default: tempered SMC over the whole record with the measurement model and the Student-t
  error model (``--method smc``), at its default particle count (400);
- reference, measured in the same run: the thesis's bootstrap particle filter with Liu-West
  moves, annealed passes and the least-squares refinement (``--method bootstrap``, 20 FE
  modes) at 2000 particles (``fe-update identify``'s default before issue 11).

Prints wall and CPU time of each, the number of simulated passages and the errors against
the truth file. Both run as ``fe-update identify`` does: the particle batches advance on
every thread of the BLAS pool (``fe_update.parallel.blas_threads``, printed;
``OMP_NUM_THREADS=1`` for one core). Target (issue 11): the default <= 15 s (today's
method: 28 s before issue 11).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.cli.identify import identification_bridge
from fe_update.examples.field_test import true_model
from fe_update.identify.workbook_runs import identify_options, identify_workbook_run
from fe_update.model import load_model
from fe_update.parallel import blas_threads
from fe_update.workbook import read_workbook

TARGET_S = 15.0
REFERENCE_PARTICLES = 2000
REPORTED = ("front_sprung_mass_kg", "rear_sprung_mass_kg", "front_suspension_N_m",
            "rear_suspension_N_m", "front_suspension_damping_Ns_m",
            "rear_suspension_damping_Ns_m")


def timed(label, wb, model, run_id, method, particles, truth):
    t0, c0 = time.perf_counter(), time.process_time()
    bridge = identification_bridge(model, None, method)
    options = identify_options(particles=particles, method=method)
    res = identify_workbook_run(wb, bridge, run_id, options, seed=0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    err = {n: 100 * (res.mean[i] / truth[n] - 1) for i, n in enumerate(res.names)
           if n in REPORTED}
    z = {n: (res.mean[i] - truth[n]) / res.std[i] for i, n in enumerate(res.names)
         if n in REPORTED}
    print(f"{label:44s} {wall:8.2f} s wall {cpu:8.2f} s CPU  ({options.particles} particles"
          f"{f', {res.evaluations} passages' if res.evaluations else ''})")
    print("    errors vs truth (%): " + ", ".join(f"{n} {e:+.1f}" for n, e in err.items()))
    print("    |mean - truth| / std: " + ", ".join(f"{abs(v):.1f}" for v in z.values()))
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workbook", default=str(ROOT / "field_data" / "example_bridge.xlsx"))
    ap.add_argument("--truth", default=None, help="truth file (default: beside the workbook)")
    ap.add_argument("--run", default="R1")
    args = ap.parse_args(argv)
    book = Path(args.workbook)
    truth = json.loads(Path(args.truth or book.with_suffix(".truth.json")).read_text())
    model = true_model(load_model(ROOT / "models" / "example_bridge.toml"),
                       truth["changes_factor"])
    wb = read_workbook(book)
    truck = truth["runs"]["truck"]
    print(f"{book.name}, run {args.run}, true bridge on the model file's mesh, Model-1, "
          f"{blas_threads()} particle thread(s)")
    wall = timed("default (tempered SMC, Student-t, logger)", wb, model, args.run, "smc", None,
                 truck)
    ref = timed(f"today's method (bootstrap PF, {REFERENCE_PARTICLES} particles)", wb, model,
                args.run, "bootstrap", REFERENCE_PARTICLES, truck)
    print(f"default / today's: {wall / ref:.2f}   target: default <= {TARGET_S:g} s "
          f"{'OK' if wall <= TARGET_S else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
