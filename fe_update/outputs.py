"""Output folders written atomically: the one mechanism every command uses.

A command writes everything into a temporary sibling of its output folder; only when that
is complete does the folder replace the old one (moved aside, then deleted), so a failed run
leaves neither a half-written folder nor a damaged earlier report behind.

An output folder is never a place that holds anything else of the user's: before any work,
:func:`check_output_folder` refuses an ``--out`` that is a file, that is (or contains) the
working folder, that holds one of the run's inputs, or whose parent cannot be written. A
folder is replaced only when it is empty or was written by fe-update (it carries the marker
file :data:`MARKER`); any other existing folder is refused, so that a mistyped ``--out``
cannot delete field data.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from fe_update.errors import InputError

#: marker file in every output folder fe-update writes (only such folders are replaced)
MARKER = ".fe-update-output"


def _is_within(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _existing_ancestor(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(path.anchor)


def check_output_folder(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                        option: str = "--out") -> Path:
    """The resolved output folder, or an InputError naming ``option`` and what is wrong.

    Refused: an existing file; the working folder or one of its parents; a folder holding one
    of ``inputs``; an existing non-empty folder without the fe-update marker; a location
    below a file or inside a folder that cannot be written.
    """
    given = Path(out)
    out = given.resolve()
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {given}: is an existing file; expected a folder "
                         "(choose another name, the file is left as it is)")
    if _is_within(Path.cwd().resolve(), out):
        raise InputError(f"{option} {given}: is the working folder or one of its parents; "
                         "expected a new or earlier output folder (e.g. reports/run1)")
    for item in inputs:
        if item is not None and _is_within(Path(item).resolve(), out):
            raise InputError(f"{option} {given}: holds the input {item}; expected a folder "
                             "that holds no input (outputs replace the whole folder)")
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).is_file():
        raise InputError(f"{option} {given}: is an existing folder that fe-update did not "
                         "write; expected a new, empty or earlier fe-update output folder "
                         "(nothing in it was changed)")
    base = _existing_ancestor(out.parent)
    if not base.is_dir():
        raise InputError(f"{option} {given}: {base} is a file, so no folder can be made "
                         "below it; expected a path inside a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{option} {given}: folder {base} cannot be written (permission "
                         "denied); expected a writable location")
    return out


def replace_folder(tmp: Path, out: Path) -> None:
    """Move the finished folder ``tmp`` onto ``out``, replacing an existing ``out``."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}")
        os.replace(out, old)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                  option: str = "--out") -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; it becomes ``out`` when the block succeeds
    and is removed when it raises. ``out`` is checked by :func:`check_output_folder` before
    the block runs and again before it is replaced."""
    inputs = tuple(inputs)
    out = check_output_folder(out, inputs, option)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    except OSError as exc:
        raise InputError(f"{option} {out}: cannot write in {out.parent} ({exc.strerror}); "
                         "expected a writable location") from None
    try:
        (tmp / MARKER).write_text("written by fe-update; this folder is replaced by the next "
                                  "run that writes here\n", encoding="utf-8")
        yield tmp
        check_output_folder(out, inputs, option)
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
