#!/usr/bin/env python
"""Benchmark: the example main job (``update_model.py``: model updating, then the truck of every
run) with the default identification (issue 11) beside today's method, measured in the same run.

    python benchmarks/main_job_example.py [--workbook W] [--model M]

- default: ``python update_model.py`` (tempered SMC over the whole record, 400 particles);
- reference: ``python update_model.py --method bootstrap`` (the thesis's particle filter,
  1000 particles: the main job's identification before issue 11).

Both on the shipped example (``field_data/example_bridge.xlsx``, four truck runs); wall and CPU
time (this process and its workers) of each, the identification stage separately (the
updating is the same in both). Target (issue 11): the main job <= 45 s on 2 cores (91 s
before issue 11).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.cli import main_job

TARGET_S = 45.0


def _cpu() -> float:
    me, kids = (resource.getrusage(resource.RUSAGE_SELF),
                resource.getrusage(resource.RUSAGE_CHILDREN))
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def timed_job(label: str, argv: list[str]) -> float:
    """Run the main job, print its wall and CPU time and the identification stage's share."""
    stages = {}
    original = main_job.identify_runs

    def identify_timed(*a, **k):
        t0 = time.perf_counter()
        out = original(*a, **k)
        stages["identify"] = time.perf_counter() - t0
        return out

    main_job.identify_runs = identify_timed
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), _cpu()
        with contextlib.redirect_stdout(io.StringIO()):
            code = main_job.main([*argv, "--out", str(Path(tmp) / "out"), "--quiet"])
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
    main_job.identify_runs = original
    print(f"{label:40s} {wall:7.1f} s wall {cpu:7.1f} s CPU  (identification "
          f"{stages.get('identify', float('nan')):.1f} s; exit code {code})")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workbook", default=str(ROOT / "field_data" / "example_bridge.xlsx"))
    ap.add_argument("--model", default=str(ROOT / "models" / "example_bridge.toml"))
    args = ap.parse_args(argv)
    base = [args.workbook, "--model", args.model]
    wall = timed_job("main job, default identification", base)
    ref = timed_job("main job, today's method (bootstrap)", [*base, "--method", "bootstrap"])
    print(f"default / today's: {wall / ref:.2f}   target: <= {TARGET_S:g} s "
          f"{'OK' if wall <= TARGET_S else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
