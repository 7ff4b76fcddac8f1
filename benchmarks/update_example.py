#!/usr/bin/env python
"""Benchmark: the whole example model update (``fe-update update`` on the shipped example).

    python benchmarks/update_example.py [--jobs J] [--workbook W] [--model M]

Prints the wall time of every stage (design FE runs, surface fits, validation runs, GA, FE
check, reports) and, as the reference measured in the same run, the time of one FE modal
analysis of the example model times the number of FE runs (the cost of a serial loop over
the same runs). Default options (``modes = "auto"``, modes sheet); ``--oma`` identifies the
modes from the 15-minute ambient record instead. Target (issue 12): < 30 s with "auto"
(26.1 s before issue 12 with --modes 7). CPU time of the main process is printed too.

Reports: the same calibration result is written twice, by today's report writer (3-D mode
shapes, ParaView files, figures drawn in parallel) and, as the reference, by the writer before
issue 15 (commit ``REFERENCE_COMMIT``: five 2-D figures drawn one after the other), run from
that commit's sources in a subprocess on the pickled result. Wall and CPU time (the process
and its workers) of both, the best of ``REPEATS`` alternate runs each. Target: today's wall
time no more than the reference's.
"""

from __future__ import annotations

import argparse
import os
import pickle
import resource
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: the report writer before issue 15 (five 2-D figures, serial), the reference of the reports
REFERENCE_COMMIT = "4a58de4"

_REFERENCE_RUN = """
import pickle, resource, sys, tempfile, time
res = pickle.load(open(sys.argv[1], "rb"))
from fe_update.report import write_update_outputs
t0, c0 = time.perf_counter(), time.process_time()
with tempfile.TemporaryDirectory() as tmp:
    write_update_outputs(res, tmp)
print(time.perf_counter() - t0, time.process_time() - c0)
"""


def _cpu_with_children() -> float:
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
        resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


#: each report writer runs this many times, alternately; the best wall and CPU time count
#: (the machine is shared: the best run is the one least disturbed by other jobs)
REPEATS = 3


def best_report_times(res, repeats: int):
    """(wall, CPU) of today's reports and of the reference (or None), best of ``repeats``
    alternate runs each."""
    ours, ref = [], []
    for _ in range(repeats):
        ours.append(time_reports(res))
        ref.append(time_reference_reports(res))
    best_ref = None if None in ref else (min(r[0] for r in ref), min(r[1] for r in ref))
    return min(o[0] for o in ours), min(o[1] for o in ours), best_ref


def time_reports(res) -> tuple[float, float]:
    """Wall and CPU seconds (this process and its render workers) of today's reports."""
    from fe_update.report import write_update_outputs

    t0, c0 = time.perf_counter(), _cpu_with_children()
    with tempfile.TemporaryDirectory() as tmp:
        write_update_outputs(res, tmp)
    return time.perf_counter() - t0, _cpu_with_children() - c0


def _for_reference(res):
    """``res`` without the fields added after ``REFERENCE_COMMIT`` (the mode choice and the
    advice of issue 12): their classes do not exist in that tree, and its writer never reads
    them."""
    from dataclasses import replace

    return replace(res, mode_choice=None, advice=None)


def time_reference_reports(res) -> tuple[float, float] | None:
    """Wall and CPU seconds of the reports written by ``REFERENCE_COMMIT``'s sources (None
    when that commit or git is not available)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        archive = tmp / "ref.tar"
        r = subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(archive),
                            REFERENCE_COMMIT, "fe_update"], capture_output=True, check=False)
        if r.returncode:
            return None
        with tarfile.open(archive) as tar:
            tar.extractall(tmp / "src", filter="data")
        (tmp / "res.pkl").write_bytes(pickle.dumps(_for_reference(res)))
        env = dict(os.environ, PYTHONPATH=str(tmp / "src"), MPLBACKEND="Agg")
        out = subprocess.run([sys.executable, "-c", _REFERENCE_RUN, str(tmp / "res.pkl")],
                             cwd=tmp, env=env, capture_output=True, text=True, check=False)
        if out.returncode:
            print(f"reference reports failed: {out.stderr.strip().splitlines()[-1]}")
            return None
        wall, cpu = map(float, out.stdout.split()[-2:])
        return wall, cpu


def main(argv=None) -> int:
    from fe_update.fe import modal_analysis
    from fe_update.model import load_model
    from fe_update.updating.calibrate import update_bridge_model
    from fe_update.workbook import read_workbook

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workbook", default=str(ROOT / "field_data" / "example_bridge.xlsx"))
    p.add_argument("--model", default=str(ROOT / "models" / "example_bridge.toml"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--oma", action="store_true", help="modes from the ambient record (OMA)")
    args = p.parse_args(argv)
    if not Path(args.workbook).exists():
        print(f"{args.workbook} does not exist: generate the example data first "
              "(the example-data generator writes field_data/example_bridge.xlsx)")
        return 1
    t0 = time.perf_counter()
    model = load_model(args.model)
    wb = read_workbook(args.workbook)
    t_read = time.perf_counter() - t0

    t0, c0 = time.perf_counter(), time.process_time()
    res = update_bridge_model(model, wb, workbook_name=args.workbook, source_model=args.model,
                              n_jobs=args.jobs, progress=False, use_oma=args.oma)
    t_update = time.perf_counter() - t0
    t_report, cpu_report, reference = best_report_times(res, REPEATS)

    c = res.calibration
    stages = {k: sum(r.timings_s[k] for r in c.rounds)
              for k in ("design_runs", "fit", "validation", "ga", "check")}
    t0 = time.perf_counter()
    n_ref = 3
    for _ in range(n_ref):
        modal_analysis(model, n_modes=res.n_fe_modes + 4)
    t_one = (time.perf_counter() - t0) / n_ref

    print(f"example update: {len(c.rounds)} rounds, {c.n_forward_runs} FE runs, "
          f"converged={c.converged}, jobs={args.jobs}")
    print(f"  read inputs              {t_read:8.2f} s")
    for k, v in stages.items():
        print(f"  {k:<24} {v:8.2f} s")
    other = t_update - sum(stages.values())
    print(f"  initial run, OMA, rest   {other:8.2f} s")
    print(f"  reports (xlsx/html/png/vtu, 3-D) {t_report:6.2f} s wall, {cpu_report:.2f} s CPU "
          f"(best of {REPEATS})")
    if reference is not None:
        ok = "✔" if t_report <= reference[0] else "✘"
        print(f"  reference: reports before issue 15 ({REFERENCE_COMMIT}, 2-D only, serial) "
              f"{reference[0]:.2f} s wall, {reference[1]:.2f} s CPU  (target: no more) {ok}")
    total = t_read + t_update + t_report
    print(f"  total                    {total:8.2f} s   (target < 30 s with modes = \"auto\"; "
          f"26.1 s before issue 12); main-process CPU {time.process_time() - c0:.2f} s")
    print(f"  modes used: {len(res.mode_choice.used)} of {len(res.mode_choice.rows)} measured "
          f"(modes = {res.mode_choice.setting!r})")
    print(f"reference: one FE modal analysis {t_one:.3f} s x {c.n_forward_runs} runs = "
          f"{t_one * c.n_forward_runs:.2f} s serial")
    for row in res.parameters:
        print(f"  {row['key']:<24} {row['initial']:.4g} -> {row['updated']:.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
