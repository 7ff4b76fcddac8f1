"""File-system helpers shared by every writer (lowest layer: no other fe_update import).

Every file is written under a temporary name beside its target and renamed over it, so a
reader never sees half of it. ``tempfile`` makes its files private (0600) and its folders
0700; the outputs get the permissions ``open()`` and ``mkdir()`` would give, i.e. those the
user's umask allows (best effort: a file system that refuses ``chmod``, e.g. vfat, keeps
its own)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def umask_mode(mode: int) -> int:
    """``mode`` with the process's umask applied (0o666 -> 0o644 under umask 022). Read from
    /proc where it is there: setting the umask to read it would race other threads' files."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            umask = next(int(line.split()[1], 8) for line in fh if line.startswith("Umask:"))
    except (OSError, StopIteration, ValueError):
        umask = os.umask(0)
        os.umask(umask)
    return mode & ~umask


def temp_file_beside(target: str | os.PathLike, prefix: str | None = None) -> Path:
    """An empty, closed temporary file in ``target``'s folder (named ``.<name>.<random>.tmp``
    or ``<prefix><random>``) with the permissions ``open()`` would give it; nothing is left
    behind if that fails."""
    target = Path(target)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=prefix or f".{target.name}.",
                               suffix="" if prefix else ".tmp")
    try:
        with contextlib.suppress(OSError):
            os.fchmod(fd, umask_mode(0o666))
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    os.close(fd)
    return Path(tmp)


def temp_folder_beside(target: str | os.PathLike, prefix: str) -> Path:
    """An empty temporary folder in ``target``'s folder with the permissions ``mkdir()``
    would give it (best effort)."""
    target = Path(target)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=prefix))
    with contextlib.suppress(OSError):
        os.chmod(tmp, umask_mode(0o777))
    return tmp
