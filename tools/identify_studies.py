#!/usr/bin/env python
"""Run the vehicle-identification studies (noise, sensor location, prior width, particles).

Usage: ``python tools/identify_studies.py --out DIR [--study noise sensor prior particles]
[--particles N] [--seed S]``. Each study simulates passages of the true truck over the 25 m
SS beam of :mod:`fe_update.identify.studies` and identifies them with the default tempered
SMC and with the thesis's bootstrap filter; it writes
``DIR/studies.xlsx`` (one sheet per study), ``DIR/study_<name>.png`` and prints the tables.
The folder is reserved before the studies and written atomically
(:class:`fe_update.outputs.RunOutputs`); its marker names this tool as its writer.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fe_update.cli import seed as seed_arg
from fe_update.identify.studies import STUDIES, StudyCase, run_study


def main(argv=None) -> int:
    from fe_update.cli import run_guarded

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--study", nargs="+", choices=sorted(STUDIES), default=list(STUDIES))
    p.add_argument("--particles", type=int, default=None,
                   help="particles of both methods (default: each method's own)")
    p.add_argument("--seed", type=seed_arg, default=0)
    return run_guarded(run, p.parse_args(argv))


def run(args) -> int:
    from fe_update.outputs import RunOutputs, name_writer
    from fe_update.report.identify_studies import write_studies

    # its folder's marker names this tool, so no other command replaces it (and it replaces
    # no other command's folder); reserved (checked and locked) before minutes of studies
    name_writer("tools/identify_studies.py")
    outputs = RunOutputs()
    outputs.folder(args.out)
    base = StudyCase(n_particles=args.particles, seed=args.seed)
    tables = {}
    for name in args.study:
        tables[name] = run_study(name, base)
        print(f"\n== study {name}\n" + tables[name].round(3).to_string(index=False))
    with outputs.staged() as tmp:
        write_studies(tables, tmp["--out"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
