"""Outputs written atomically and exclusively: the one mechanism every command uses.

A command names its outputs before any work: output folders (``--out``, ``--plots``) and
output files (``--json``, a template's ``OUT.xlsx``). :class:`RunOutputs` checks each one
(:func:`check_output_folder`, :func:`check_output_file`) and locks it, so that a mistyped path
fails at once, before minutes of work, and a second run on the same output stops with one
line. At the end everything is written into temporary siblings of the targets, and only when
all of them are complete are they renamed into place together (all or nothing; a failure half
way through the renames puts the earlier outputs back). Signals are held back during the
renames, so an interruption never leaves an output half replaced.

An output folder is never a place that holds anything else of the user's: refused are an
``--out`` that is a file, that is (or contains) the working folder, that holds one of the
run's inputs, or whose parent cannot be written. A folder is replaced only when it is empty
or was written by fe-update (it carries the marker file :data:`MARKER`); any other existing
folder is refused, so that a mistyped ``--out`` cannot delete field data. The marker names
the command and option that wrote the folder (:func:`name_writer`), and only the same one
replaces it (``update_model.py --out`` and ``fe-update update --out`` count as one): two
stabilisation plots never replace a calibration report by a slip of the option. A marker
without a writer (written before this rule) is replaced by any command. An output file may
replace an earlier regular file, never an input, a folder or a device.

Locks are ``flock`` locks on a file ``.<name>.fe-update-lock`` beside each target: the kernel
releases them when the process ends, however it ends, so a killed run never blocks the next
one.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import stat
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from fe_update.errors import InputError
from fe_update.files import temp_file_beside, temp_folder_beside

#: marker file in every output folder fe-update writes (only such folders are replaced)
MARKER = ".fe-update-output"
#: suffix of the lock file beside each output while a run holds it
LOCK_SUFFIX = ".fe-update-lock"
_MARKER_TEXT = ("written by fe-update; this folder is replaced by the next run of the same "
                "command that writes here\n")
#: the marker's line that names its writer
_WRITER_LINE = "writer: "
#: writers that write the same folder (the main job is the update plus the identification)
_SAME_WRITER = {"update_model.py --out": "fe-update update --out"}
#: the command running (``fe-update oma``, ``update_model.py``; "" when not named)
_WRITER = [""]


def name_writer(command: str) -> None:
    """Name the command that writes this run's outputs (the CLI does, once it is parsed)."""
    _WRITER[0] = command


def _writer(option: str) -> str:
    """This run's writer of ``option`` ("" when the command is not named)."""
    return f"{_WRITER[0]} {option}" if _WRITER[0] else ""


def _same_writer(a: str, b: str) -> bool:
    return _SAME_WRITER.get(a, a) == _SAME_WRITER.get(b, b)


def _writer_of(folder: Path) -> str:
    """The writer a folder's marker names ("" when it names none)."""
    try:
        lines = (folder / MARKER).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return ""
    return next((ln[len(_WRITER_LINE):].strip() for ln in lines
                 if ln.startswith(_WRITER_LINE)), "")


def _is_within(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _existing_ancestor(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if os.path.lexists(candidate):
            return candidate
    return Path(path.anchor)


def _check_location(given: Path, target: Path, inputs, option: str) -> None:
    """Refusals shared by folders and files: the working folder, an input, no writable parent."""
    if _is_within(Path.cwd().resolve(), target):
        raise InputError(f"{option} {given}: is the working folder or one of its parents; "
                         "expected a new or earlier output folder (e.g. reports/run1)")
    for item in inputs:
        if item is not None and _is_within(Path(item).resolve(), target):
            what = "is" if Path(item).resolve() == target else "holds"
            raise InputError(f"{option} {given}: {what} the input {item}; expected an output "
                             "that is not an input (outputs replace what is there)")
    base = _existing_ancestor(target.parent)
    if not base.is_dir():
        raise InputError(f"{option} {given}: {base} is a file, so nothing can be made below "
                         "it; expected a path inside a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{option} {given}: folder {base} cannot be written (permission "
                         "denied); expected a writable location")


def check_output_folder(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                        option: str = "--out") -> Path:
    """The resolved output folder, or an InputError naming ``option`` and what is wrong.

    Refused: an existing file; the working folder or one of its parents; a folder holding one
    of ``inputs``; an existing non-empty folder without the fe-update marker, or whose
    marker names another writer (module docstring); a location below a file or inside a
    folder that cannot be written.
    """
    given = Path(out)
    out = given.resolve()
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {given}: is an existing file; expected a folder "
                         "(choose another name, the file is left as it is)")
    _check_location(given, out, inputs, option)
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).is_file():
        raise InputError(f"{option} {given}: is an existing folder that fe-update did not "
                         "write; expected a new, empty or earlier fe-update output folder "
                         "(nothing in it was changed)")
    if out.is_dir() and (out / MARKER).is_file():
        earlier, now = _writer_of(out), _writer(option)
        if earlier and now and not _same_writer(earlier, now):
            raise InputError(f"{option} {given}: holds the output of '{earlier}', which "
                             f"'{now}' does not replace; expected a new folder or an earlier "
                             f"output of '{now}' (remove the folder to reuse its name)")
    return out


def check_output_file(path: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                      option: str = "--json") -> Path:
    """The resolved output file, or an InputError naming ``option`` and what is wrong.

    Refused: an existing folder, device, pipe or socket; one of ``inputs``; the working folder;
    a location below a file or inside a folder that cannot be written. An existing regular
    file is replaced when the run succeeds.
    """
    given = Path(path)
    target = given.resolve()
    if str(path).endswith(os.sep) or target.is_dir():
        raise InputError(f"{option} {given}: is a folder; expected a file name (e.g. "
                         f"{given / 'out.json'})")
    if os.path.lexists(target) and not stat.S_ISREG(os.stat(target).st_mode):
        raise InputError(f"{option} {given}: is not a regular file (a device, pipe or "
                         "socket); expected a file name")
    _check_location(given, target, inputs, option)
    return target


# ---------------------------------------------------------------------------- locks


@dataclass
class _Lock:
    """An exclusive ``flock`` on ``path`` (created, and removed again on release)."""

    path: Path
    fd: int = -1

    def acquire(self, option: str, given: Path) -> None:
        while True:  # the file may be removed by its holder between our open and our flock
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 32).decode("ascii", "replace").strip() or "?"
                os.close(fd)
                raise InputError(f"{option} {given}: another fe-update run (process {holder}) "
                                 "is writing this output; wait for it to finish or choose "
                                 "another name") from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        self.fd = fd

    def release(self) -> None:
        if self.fd < 0:
            return
        with contextlib.suppress(OSError):  # unlink while still holding it (see acquire)
            os.unlink(self.path)
        os.close(self.fd)
        self.fd = -1


@dataclass
class _Target:
    """One reserved output: where it goes, its lock and the folders made for it."""

    kind: str  # "folder" or "file"
    path: Path
    given: Path
    option: str
    lock: _Lock
    made: list[Path] = field(default_factory=list)
    users: int = 1

    def release(self) -> None:
        self.lock.release()
        for folder in reversed(self.made):  # the parents made for it, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        self.made = []


#: outputs reserved by this process, by resolved path (shared by nested reservations)
_RESERVED: dict[Path, _Target] = {}
#: outputs published since :func:`begin_run`
_PUBLISHED: list[Path] = []


def _make_parents(target: Path, option: str, given: Path) -> list[Path]:
    missing = [p for p in (target.parent, *target.parent.parents) if not p.exists()]
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {given}: cannot write in {target.parent} "
                         f"({exc.strerror}); expected a writable location") from None
    return list(reversed(missing))


def _reserve(kind: str, path, inputs, option: str) -> _Target:
    check = check_output_folder if kind == "folder" else check_output_file
    resolved = check(path, inputs, option)
    held = _RESERVED.get(resolved)
    if held is not None:
        if held.kind != kind:
            raise InputError(f"{option} {path}: is also given as {held.option} {held.given}; "
                             "expected different outputs")
        held.users += 1
        return held
    given = Path(path)
    made = _make_parents(resolved, option, given)
    lock = _Lock(resolved.with_name(f".{resolved.name}{LOCK_SUFFIX}"))
    target = _Target(kind, resolved, given, option, lock, made)
    try:
        lock.acquire(option, given)
    except OSError as exc:
        target.release()
        raise InputError(f"{option} {given}: cannot write in {resolved.parent} "
                         f"({exc.strerror}); expected a writable location") from None
    except InputError:
        target.release()
        raise
    _RESERVED[resolved] = target
    return target


def _unreserve(target: _Target) -> None:
    target.users -= 1
    if target.users <= 0 and _RESERVED.get(target.path) is target:
        del _RESERVED[target.path]
        target.release()


def begin_run() -> None:
    """A command starts (the command guard calls it): nothing published yet, no writer
    named."""
    _PUBLISHED.clear()
    _WRITER[0] = ""


def end_run() -> tuple[Path, ...]:
    """A command ends: release every output still reserved, forget its writer's name;
    return what was published."""
    for target in list(_RESERVED.values()):
        target.users = 0
        _unreserve(target)
    _WRITER[0] = ""
    return tuple(_PUBLISHED)


def published() -> tuple[Path, ...]:
    """The outputs published since :func:`begin_run`."""
    return tuple(_PUBLISHED)


# ---------------------------------------------------------------------------- publishing


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT/SIGTERM back while outputs are renamed; deliver them afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    names = [s for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
             if signal.getsignal(s) not in (signal.SIG_IGN, None)]
    previous = {s: signal.signal(s, lambda signum, _frame: pending.append(signum))
                for s in names}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)


def _stage(target: _Target) -> Path:
    """A temporary sibling of ``target`` (a folder with the marker, or a file name)."""
    name = target.path.name
    try:
        if target.kind == "folder":
            tmp = temp_folder_beside(target.path, prefix=f".{name}.tmp-")
            try:
                writer = _writer(target.option)
                (tmp / MARKER).write_text(
                    _MARKER_TEXT + (f"{_WRITER_LINE}{writer}\n" if writer else ""),
                    encoding="utf-8")
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
            return tmp
        return temp_file_beside(target.path, prefix=f".{name}.tmp-")
    except OSError as exc:
        raise InputError(f"{target.option} {target.given}: cannot write in "
                         f"{target.path.parent} ({exc.strerror}); expected a writable "
                         "location") from None


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        with contextlib.suppress(OSError):
            os.unlink(path)


def _publish(pairs: list[tuple[Path, _Target]]) -> None:
    """Rename every staged ``tmp`` onto its target; on a failure undo the renames done."""
    done: list[tuple[Path, Path | None]] = []
    try:
        for tmp, target in pairs:
            aside = None
            if os.path.lexists(target.path):
                aside = target.path.with_name(f".{target.path.name}.old-{os.getpid()}")
                _remove(aside)
                os.replace(target.path, aside)
            done.append((target.path, aside))
            os.replace(tmp, target.path)
    except OSError:
        for path, aside in reversed(done):
            _remove(path)
            if aside is not None and os.path.lexists(aside):
                os.replace(aside, path)
        raise
    for path, aside in done:
        _PUBLISHED.append(path)
        if aside is not None:
            _remove(aside)


class RunOutputs:
    """The outputs of one run: reserved (checked and locked) before the work, staged and
    published together at the end.

    >>> outputs = RunOutputs(inputs=[scenario])          # doctest: +SKIP
    >>> outputs.folder(args.out)                         # refused here, before any work
    >>> with outputs.staged() as tmp:                    # after the work
    ...     write_csv(tmp["--out"] / "response.csv")
    """

    def __init__(self, inputs: Iterable[str | os.PathLike] = ()):
        self.inputs = tuple(i for i in inputs if i is not None)
        self._targets: dict[str, _Target] = {}

    def folder(self, path: str | os.PathLike | None, option: str = "--out") -> Path | None:
        """Reserve an output folder (None: the option was not given)."""
        return self._add("folder", path, option)

    def file(self, path: str | os.PathLike | None, option: str = "--json") -> Path | None:
        """Reserve an output file (None: the option was not given)."""
        return self._add("file", path, option)

    def _add(self, kind: str, path, option: str) -> Path | None:
        if path is None:
            return None
        target = _reserve(kind, path, self.inputs, option)
        for other in self._targets.values():
            if _is_within(target.path, other.path) or _is_within(other.path, target.path):
                _unreserve(target)
                raise InputError(f"{option} {path}: lies inside (or holds) {other.option} "
                                 f"{other.given}; expected separate outputs")
        self._targets[option] = target
        return target.path

    def _recheck(self) -> None:
        for option, t in self._targets.items():
            check = check_output_folder if t.kind == "folder" else check_output_file
            check(t.given, self.inputs, option)

    @contextlib.contextmanager
    def staged(self) -> Iterator[dict[str, Path]]:
        """Yield ``{option: temporary path}``; when the block succeeds every output is
        renamed into place (all or nothing), when it raises the temporary paths are
        removed and the earlier outputs are left as they were."""
        tmps: dict[str, Path] = {}
        try:
            for option, target in self._targets.items():
                tmps[option] = _stage(target)
            yield dict(tmps)
            self._recheck()
            with _signals_held():
                _publish([(tmps[o], t) for o, t in self._targets.items()])
        finally:
            for tmp in tmps.values():
                _remove(tmp)
            self.release()

    def release(self) -> None:
        """Give the reserved outputs back (their locks, and parent folders made but unused)."""
        for target in self._targets.values():
            _unreserve(target)
        self._targets = {}


@contextlib.contextmanager
def staged_folder(out: str | os.PathLike, inputs: Iterable[str | os.PathLike] = (),
                  option: str = "--out") -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; it becomes ``out`` when the block succeeds
    and is removed when it raises. ``out`` is checked and locked (:class:`RunOutputs`)
    before the block runs and checked again before it is replaced."""
    outputs = RunOutputs(inputs)
    outputs.folder(out, option)
    with outputs.staged() as tmp:
        yield tmp[option]
