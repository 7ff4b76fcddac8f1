"""``fe-update import OUT.xlsx --channels MAP.csv DATA [DATA ...]``: a field workbook from the
data logger's files (CSV, UFF58, TDMS). See :mod:`fe_update.workbook.importer`."""

from __future__ import annotations

import argparse
from pathlib import Path

from fe_update.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser("import", help="write a field workbook from logger files "
                                             "(CSV, UFF58, TDMS) and a channel table")
    p.add_argument("out", metavar="OUT.xlsx", help="workbook to write")
    p.add_argument("data", nargs="+", metavar="DATA",
                   help="logger file(s): .csv, .uff/.unv (dataset 58), .tdms; several files "
                        "make a multi-setup test (one setup per file)")
    p.add_argument("--channels", required=True, metavar="MAP.csv",
                   help="channel table: channel, sensor_id, x_m, y_m, unit (g or m/s2)"
                        "[, direction][, file]")
    p.add_argument("--references", default="",
                   help="multi-setup: reference sensor ids, comma separated")
    p.add_argument("--resample", type=float, metavar="HZ",
                   help="resample every channel to HZ (refused unless asked)")
    p.add_argument("--bridge", default="", help="test_info bridge name")
    p.add_argument("--date", default="", help="test_info date")
    p.add_argument("--force", action="store_true", help="overwrite OUT.xlsx if it exists")
    p.add_argument("--quiet", action="store_true",
                   help="no progress lines (stage names, elapsed time and ETA on stderr)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fe_update.cli.progress import TerminalProgress
    from fe_update.workbook import write_workbook
    from fe_update.workbook.importer import import_workbook

    out = Path(args.out)
    if out.suffix.lower() != ".xlsx":
        raise InputError(f"{out}: expected a file name ending in .xlsx")
    if out.exists() and not args.force:
        raise InputError(f"{out}: already exists; pass --force to overwrite it")
    if not out.parent.is_dir():
        raise InputError(f"{out}: folder {str(out.parent)!r} does not exist")
    refs = tuple(s.strip() for s in args.references.split(",") if s.strip())
    progress = TerminalProgress(quiet=args.quiet)
    wb = import_workbook(args.data, args.channels, references=refs, resample_hz=args.resample,
                         bridge=args.bridge, date=args.date, progress=progress)
    progress.stage(f"writing {out.name}")
    write_workbook(out, wb)
    progress.close()
    what = "ambient record" if wb.ambient is not None else f"{len(wb.setups)} setups"
    n = wb.ambient.n_samples if wb.ambient is not None else sum(
        s.record.n_samples for s in wb.setups)
    print(f"wrote {out}: {len(wb.sensors)} sensors, {what}, {n} samples at "
          f"{wb.test_info.sampling_rate_hz:g} Hz (accelerations in m/s2)")
    return 0
