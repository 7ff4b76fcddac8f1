"""How progress is shown on the terminal (the engines only call :class:`Progress` methods).

Every stage is shown with its name and the time since the command started. On a terminal a
counted stage is a tqdm bar with its rate and ETA; in a pipe (or a log file) stages and
completions become plain log lines, a counted stage logs every tenth of its work with the
elapsed time and an ETA (the stage's rate so far times what is left), and a long stage without
a count says it is still running every :data:`HEARTBEAT_S` seconds. ``quiet`` shows nothing.

:meth:`TerminalProgress.sequence` wraps the progress given to an engine that calls
``stage()`` once per item of a known number of items (the runs of a workbook): each stage then
counts as one item of the sequence, with an ETA from the mean time per item.
"""

from __future__ import annotations

import sys
import threading
import time

from tqdm import tqdm

#: seconds between "still running" lines of an uncounted stage in a pipe
HEARTBEAT_S = 30.0
#: when the running command started (:func:`command_started`; None: not told)
_COMMAND_START: list[float | None] = [None]


def command_started() -> None:
    """The command starts now (the command guard says so): every TerminalProgress of it
    counts from here, so the main job's identification does not restart the clock."""
    _COMMAND_START[0] = time.perf_counter()


def command_ended() -> None:
    """The command has ended: a later TerminalProgress counts from its own start."""
    _COMMAND_START[0] = None


def clock(seconds: float) -> str:
    """``83.4`` -> ``1:23``; ``4000`` -> ``1:06:40``."""
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class TerminalProgress:
    """:class:`fe_update.progress.Progress` on stderr: bars on a TTY, log lines in a pipe."""

    def __init__(self, stream=None, quiet: bool = False, heartbeat_s: float = HEARTBEAT_S):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.heartbeat_s = heartbeat_s
        started = _COMMAND_START[0]
        self._start = time.perf_counter() if started is None else started
        self._bar = None
        self._name = ""
        self._total = None
        self._done = 0
        self._t0 = self._start
        self._beat: threading.Event | None = None

    # ------------------------------------------------------------------ helpers
    def _line(self, text: str) -> None:
        if not self.quiet:
            print(f"[{clock(time.perf_counter() - self._start)}] {text}", file=self.stream,
                  flush=True)

    def _end_stage(self) -> None:
        if self._beat is not None:
            self._beat.set()
            self._beat = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        if self._name and not self.quiet:
            elapsed = time.perf_counter() - self._t0
            count = f"{self._done}/{self._total} " if self._total else ""
            self._line(f"{self._name}: {count}done in {elapsed:.1f} s")

    def _heartbeat(self, name: str, stop: threading.Event) -> None:
        while not stop.wait(self.heartbeat_s):
            self._line(f"{name}: still running, {time.perf_counter() - self._t0:.0f} s")

    def eta_s(self) -> float | None:
        """Seconds left in the current counted stage at its rate so far (None: not known)."""
        if not self._total or not self._done:
            return None
        elapsed = time.perf_counter() - self._t0
        return elapsed / self._done * (self._total - self._done)

    # ------------------------------------------------------------------ Progress
    def stage(self, name: str, total: int | None = None, note: str = "") -> None:
        """A stage starts (``note``: shown at its start only, e.g. an ETA)."""
        self._end_stage()
        self._name, self._total, self._done, self._t0 = name, total, 0, time.perf_counter()
        if self.quiet:
            return
        if self.tty and total:
            self._bar = tqdm(total=total, desc=f"[{clock(self._t0 - self._start)}] {name}",
                             unit="run", file=self.stream, leave=False)
            return
        self._line(f"{name}" + (f": {total} to do" if total else "") + " ..." + note)
        if not self.tty and not total and self.heartbeat_s > 0:
            self._beat = threading.Event()
            threading.Thread(target=self._heartbeat, args=(name, self._beat),
                             daemon=True).start()

    def advance(self, n: int = 1) -> None:
        self._done += n
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.update(n)
        elif self._total and not self.tty:
            step = max(1, -(-self._total // 10))  # about ten lines a stage
            if self._done % step == 0 or self._done == self._total:
                elapsed = time.perf_counter() - self._t0
                eta = self.eta_s()
                left = f", ETA {clock(eta)}" if eta and self._done < self._total else ""
                self._line(f"{self._name}: {self._done}/{self._total} "
                           f"({100 * self._done / self._total:.0f} %) in {elapsed:.1f} s{left}")

    def close(self) -> None:
        self._end_stage()
        self._name = ""

    def sequence(self, name: str, total: int) -> SequenceProgress:
        """A Progress for an engine that calls ``stage()`` once per item of ``total``."""
        return SequenceProgress(self, name, total)


class SequenceProgress:
    """Each ``stage()`` call is the next of ``total`` items: the line names the item, its
    number and the ETA of the whole sequence from the mean time per finished item."""

    def __init__(self, terminal: TerminalProgress, name: str, total: int):
        self.terminal, self.name, self.total = terminal, name, total
        self._count = 0
        self._t0 = time.perf_counter()

    def stage(self, name: str, total: int | None = None) -> None:
        done = self._count
        self._count += 1
        eta = ""
        if done:
            per_item = (time.perf_counter() - self._t0) / done
            eta = f" (ETA {clock(per_item * (self.total - done))} for the {self.name})"
        self.terminal.stage(f"{self.name} {self._count}/{self.total}: {name}", total, eta)

    def advance(self, n: int = 1) -> None:
        self.terminal.advance(n)

    def close(self) -> None:
        self.terminal.close()
