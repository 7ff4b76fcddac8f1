#!/usr/bin/env python
"""Regenerate the identification acceptance records and their truth files.

    python tools/make_identify_records.py                 # every case
    python tools/make_identify_records.py model1_seed3    # one case

Writes ``tests/identify/data/<case>.xlsx`` and ``<case>.truth.json`` (see
:mod:`fe_update.examples.acceptance_runs`; the chain is
:mod:`fe_update.examples.independent_runs`). A case takes 10-20 minutes on one core (the
fine-mesh bridge is integrated directly at 2 kHz, several relaxation sweeps per run).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.examples.acceptance_runs import CASES, acceptance_case
from fe_update.model import load_model
from tools.make_example_data import write_book_and_truth

OUT = ROOT / "tests" / "identify" / "data"


def write_case(case, out_dir: Path = OUT) -> tuple[Path, Path]:
    model = load_model(ROOT / "models" / "example_bridge.toml")
    wb, truth = acceptance_case(model, case)
    return write_book_and_truth(wb, truth, out_dir / f"{case.name}.xlsx")


def main(argv: list[str]) -> int:
    known = {c.name: c for c in CASES}
    names = argv or list(known)
    for name in names:
        if name not in known:
            print(f"error: unknown case {name!r}; choose from {sorted(known)}", file=sys.stderr)
            return 2
    for name in names:
        t0 = time.perf_counter()
        book, truth = write_case(known[name])
        print(f"wrote {book.relative_to(ROOT)} and {truth.relative_to(ROOT)} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
