"""File-system helpers shared by every writer (lowest layer: no other fe_update import).

Every file is written under a temporary name beside its target and renamed over it, so a
reader never sees half of it. ``tempfile`` makes its files private (0600) and its folders
0700; the outputs get the permissions ``open()`` and ``mkdir()`` would give, i.e. those the
user's umask allows."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def umask_mode(mode: int) -> int:
    """``mode`` with the process's umask applied (0o666 -> 0o644 under umask 022)."""
    umask = os.umask(0)
    os.umask(umask)
    return mode & ~umask


def temp_file_beside(target: str | os.PathLike, prefix: str | None = None) -> Path:
    """An empty, closed temporary file in ``target``'s folder (named ``.<name>.<random>.tmp``
    or ``<prefix><random>``) with the permissions ``open()`` would give it."""
    target = Path(target)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=prefix or f".{target.name}.",
                               suffix="" if prefix else ".tmp")
    os.close(fd)
    os.chmod(tmp, umask_mode(0o666))
    return Path(tmp)


def temp_folder_beside(target: str | os.PathLike, prefix: str) -> Path:
    """An empty temporary folder in ``target``'s folder with the permissions ``mkdir()``
    would give it."""
    target = Path(target)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=prefix))
    os.chmod(tmp, umask_mode(0o777))
    return tmp
