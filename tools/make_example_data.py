#!/usr/bin/env python
"""Regenerate the shipped example field tests and their truth files.

    python tools/make_example_data.py            # all examples
    python tools/make_example_data.py example_bridge

Writes ``field_data/<name>.xlsx`` and ``field_data/<name>.truth.json``. The true bridge is
``models/<name>.toml`` with the parameter changes stated below; tests compare the pipeline's
results against the truth file, so nothing is hard-coded anywhere else.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fe_update.examples import ExampleSpec, make_field_test
from fe_update.examples.independent_runs import EXAMPLE_RUNS, make_independent_runs
from fe_update.model import load_model
from fe_update.workbook import write_workbook

#: the true bridges: factors on the nominal model's values
EXAMPLES = {
    "example_bridge": ExampleSpec(
        changes={"deck.E_Pa": 0.88, "girder.E_Pa": 1.08, "bearings.vertical_N_m": 0.6},
        runs=EXAMPLE_RUNS, seed=20261112),
    "two_span_bridge": ExampleSpec(
        changes={"deck.E_Pa": 0.92, "girder.E_Pa": 1.10}, seed=20261113),
}


def write_example(name: str, out_dir: Path = ROOT / "field_data") -> tuple[Path, Path]:
    spec = EXAMPLES[name]
    model = load_model(ROOT / "models" / f"{name}.toml")
    maker = make_independent_runs if spec.runs else None
    wb, truth = make_field_test(model, spec, run_maker=maker)
    return write_book_and_truth(wb, truth, out_dir / f"{name}.xlsx")


def write_book_and_truth(wb, truth: dict, book: Path) -> tuple[Path, Path]:
    """Write the workbook ``book`` and its ``.truth.json`` beside it (each atomically)."""
    book.parent.mkdir(parents=True, exist_ok=True)
    truth_path = book.with_suffix(".truth.json")
    write_workbook(book, wb)
    fd, tmp = tempfile.mkstemp(dir=book.parent, suffix=".json.tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(truth, fh, indent=2)
    os.replace(tmp, truth_path)
    return book, truth_path


def main(argv: list[str]) -> int:
    names = argv or list(EXAMPLES)
    for name in names:
        if name not in EXAMPLES:
            print(f"error: unknown example {name!r}; choose from {sorted(EXAMPLES)}",
                  file=sys.stderr)
            return 2
        book, truth = write_example(name)
        print(f"wrote {book.relative_to(ROOT)} and {truth.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
