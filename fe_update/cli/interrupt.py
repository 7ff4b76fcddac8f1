"""SIGINT, SIGTERM and SIGHUP stop a command cleanly.

While a command runs, each of these signals raises :class:`Interrupted` in the main thread
(a :class:`KeyboardInterrupt`, so ``except Exception`` does not swallow it). The exception
unwinds the command like any error: joblib aborts its parallel batch and kills its workers,
:class:`fe_update.outputs.RunOutputs` removes the temporary outputs and releases its locks,
and an earlier output is left as it was. The guard then stops any worker process still alive
(:func:`stop_workers`) and exits with 128 + the signal number (130 for SIGINT, 143 for
SIGTERM, 129 for SIGHUP) after one line saying the run was interrupted.

A second signal during that clean-up is ignored, so that a repeated Ctrl-C cannot break the
clean-up half way. A signal that is ignored when the command starts (``nohup``, a background
job of a non-interactive shell) stays ignored.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import threading
from collections.abc import Iterator

#: the signals that stop a command (each exits with 128 + its number)
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: seconds a worker gets to stop after SIGTERM before it is killed
WORKER_GRACE_S = 2.0


class Interrupted(KeyboardInterrupt):
    """The run was stopped by signal ``signum``."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum

    @property
    def signal_name(self) -> str:
        return signal.Signals(self.signum).name


class _Handler:
    """Raise :class:`Interrupted` on the first signal; ignore the ones during the clean-up."""

    def __init__(self) -> None:
        self.fired = False
        #: the signal that stopped the run (None: not stopped by a signal)
        self.received: int | None = None

    def __call__(self, signum, _frame) -> None:
        if self.fired:
            return
        self.fired = True
        self.received = int(signum)
        raise Interrupted(signum)

    def interruption(self, exc: BaseException) -> KeyboardInterrupt | None:
        """The interruption behind ``exc``: ``exc`` itself when it is one, an
        :class:`Interrupted` when a signal arrived and ``exc`` is what the unwinding raised
        instead (e.g. joblib reporting the workers it killed), else None."""
        if isinstance(exc, KeyboardInterrupt):
            return exc
        return Interrupted(self.received) if self.received is not None else None

    def finishing(self) -> None:
        """The command returned or raised: signals from now on are ignored."""
        self.fired = True


@contextlib.contextmanager
def signals_stop_the_run() -> Iterator[_Handler]:
    """Install the handlers for the block (main thread only; restored afterwards)."""
    handler = _Handler()
    if threading.current_thread() is not threading.main_thread():
        yield handler
        return
    previous = {}
    for signum in STOP_SIGNALS:
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, handler)
    try:
        yield handler
    finally:
        handler.fired = True  # a signal from here on is part of the clean-up: ignored
        for signum, old in previous.items():
            signal.signal(signum, old if old is not None else signal.SIG_DFL)


def stop_workers() -> None:
    """Stop the worker processes this process started (loky/joblib, multiprocessing).

    joblib already kills the workers of an aborted batch; this also ends the idle workers of
    loky's reusable executor, which otherwise live on for minutes.
    """
    loky = sys.modules.get("joblib.externals.loky.reusable_executor")
    executor = getattr(loky, "_executor", None)
    if executor is not None:
        with contextlib.suppress(Exception):
            executor.shutdown(wait=True, kill_workers=True)
    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(WORKER_GRACE_S)
        if child.is_alive():
            child.kill()
            child.join(WORKER_GRACE_S)


def interrupted_message(exc: KeyboardInterrupt, published: bool) -> str:
    """The one line printed when a run was interrupted."""
    name = getattr(exc, "signal_name", "SIGINT")
    if published:
        return (f"interrupted ({name}) after the outputs were written; they are complete, "
                "the rest of the run was skipped")
    return (f"interrupted ({name}): the run was stopped before its outputs were written; "
            "nothing was changed (temporary files removed, an earlier output left as it was)")


def exit_code(exc: KeyboardInterrupt) -> int:
    """128 + the signal number (130 for a KeyboardInterrupt without one)."""
    return getattr(exc, "exit_code", 128 + signal.SIGINT)
