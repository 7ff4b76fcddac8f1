"""How progress is shown on the terminal (the engines only call :class:`Progress` methods).

On a terminal each counted stage is a tqdm bar with its name, rate and ETA; in a pipe (or a
log file) stages and completions become plain lines; ``quiet`` shows nothing.
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm


class TerminalProgress:
    """:class:`fe_update.progress.Progress` on stderr: bars on a TTY, log lines in a pipe."""

    def __init__(self, stream=None, quiet: bool = False):
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar = None
        self._name = ""
        self._total = None
        self._done = 0
        self._t0 = 0.0

    def _close_bar(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def stage(self, name: str, total: int | None = None) -> None:
        self._close_bar()
        self._name, self._total, self._done, self._t0 = name, total, 0, time.perf_counter()
        if self.quiet:
            return
        if self.tty and total:
            self._bar = tqdm(total=total, desc=name, unit="run", file=self.stream, leave=False)
        else:
            count = f" ({total})" if total else ""
            print(f"{name}{count} ...", file=self.stream, flush=True)

    def advance(self, n: int = 1) -> None:
        self._done += n
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.update(n)
        elif self._total and not self.tty:
            step = max(1, self._total // 10)
            if self._done % step == 0 or self._done == self._total:
                elapsed = time.perf_counter() - self._t0
                print(f"  {self._name}: {self._done}/{self._total} done in {elapsed:.1f} s",
                      file=self.stream, flush=True)

    def close(self) -> None:
        self._close_bar()
