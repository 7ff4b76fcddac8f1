#!/usr/bin/env python
"""Benchmark: the example main job (``update_model.py``: model updating, then the truck of every
run) with the default identification (issue 11) beside today's method, measured in the same run.

    python benchmarks/main_job_example.py [--workbook W] [--model M]

- default: ``python update_model.py`` (tempered SMC over the whole record, 400 particles);
- reference: ``python update_model.py --method bootstrap`` (the thesis's particle filter,
  1000 particles: the main job's identification before issue 11).

Both on the shipped example (``field_data/example_bridge.xlsx``, four truck runs), each in a
fresh interpreter, as a user starts it (its imports and its worker processes are inside the
time: the second job reuses nothing of the first). Printed: wall and CPU time (the job and
every worker it waited for) and the identification stage's wall time (the updating is the same
in both). Target (issue 11): the main job <= 45 s on 2 cores (91 s before issue 11).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TARGET_S = 45.0

#: the main job in a fresh interpreter, its identification stage timed (printed as JSON on
#: stderr's last line)
_JOB = """
import json, sys, time
from fe_update.cli import main_job
stage = {}
original = main_job.identify_runs
def timed(*a, **k):
    t0 = time.perf_counter()
    out = original(*a, **k)
    stage["identify_s"] = time.perf_counter() - t0
    return out
main_job.identify_runs = timed
code = main_job.main(sys.argv[1:])
print(json.dumps(stage), file=sys.stderr)
sys.exit(code)
"""


def _children_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def timed_job(label: str, argv: list[str]) -> float:
    """Run the main job in a fresh interpreter; print its wall and CPU time and the
    identification stage's wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-c", _JOB, *argv, "--out", str(Path(tmp) / "out"), "--quiet"]
        t0, c0 = time.perf_counter(), _children_cpu()
        done = subprocess.run(cmd, check=False, cwd=ROOT, capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    lines = done.stderr.strip().splitlines()
    try:
        stage = json.loads(lines[-1]) if lines else {}
    except json.JSONDecodeError:
        stage = {}
    if done.returncode not in (0, 3):
        print(done.stderr[-2000:], file=sys.stderr)
    print(f"{label:40s} {wall:7.1f} s wall {cpu:7.1f} s CPU  (identification "
          f"{stage.get('identify_s', float('nan')):.1f} s; exit code {done.returncode})")
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workbook", default=str(ROOT / "field_data" / "example_bridge.xlsx"))
    ap.add_argument("--model", default=str(ROOT / "models" / "example_bridge.toml"))
    args = ap.parse_args(argv)
    base = [str(Path(args.workbook).resolve()), "--model", str(Path(args.model).resolve())]
    wall = timed_job("main job, default identification", base)
    ref = timed_job("main job, today's method (bootstrap)", [*base, "--method", "bootstrap"])
    print(f"default / today's: {wall / ref:.2f}   target: <= {TARGET_S:g} s "
          f"{'OK' if wall <= TARGET_S else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
