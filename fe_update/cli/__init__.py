"""``fe-update``: the command-line entry. Only this layer touches files and the terminal.

One module of this package per command (``modal``, ``workbook``, ``oma``, ``update``,
``simulate``, ``daf``, ``identify``; ``main_job`` is ``update_model.py``). Each defines
``register(subparsers)``: it adds a parser and sets ``func`` to a callable ``run(args) -> int``
that parses, calls one domain function and formats.
Every :class:`~fe_update.errors.InputError` or :class:`~fe_update.errors.ModelError` is printed
as one line on stderr and the exit code is 2, with no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from fe_update.errors import InputError, ModelError

#: subcommand -> module that registers it
SUBCOMMANDS = {
    "modal": "fe_update.cli.modal",
    "template": "fe_update.cli.workbook",
    "check-workbook": "fe_update.cli.workbook",
    "oma": "fe_update.cli.oma",
    "update": "fe_update.cli.update",
    "simulate": "fe_update.cli.simulate",
    "daf": "fe_update.cli.daf",
    "identify": "fe_update.cli.identify",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fe-update", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for module_name in dict.fromkeys(SUBCOMMANDS.values()):  # each module registers once
        importlib.import_module(module_name).register(sub)
    return parser


def run_guarded(func, args) -> int:
    """Run a subcommand; user-facing errors become one line and exit code 2."""
    try:
        return int(func(args) or 0)
    except (InputError, ModelError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return run_guarded(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
