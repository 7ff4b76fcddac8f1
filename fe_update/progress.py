"""Progress reporting from the engines, without drawing anything.

Engines (FE design runs, DAF cells, identification runs) take a ``progress`` object and tell
it what they do; only the command layer decides how it is shown (a bar with an ETA on a
terminal, plain log lines in a pipe, nothing with ``--quiet``: :mod:`fe_update.cli.progress`).
"""

from __future__ import annotations

from typing import Protocol


class Progress(Protocol):
    """What an engine may say about its progress."""

    def stage(self, name: str, total: int | None = None) -> None:
        """A named stage starts; ``total`` units of work follow (None: not counted)."""

    def advance(self, n: int = 1) -> None:
        """``n`` units of the current stage are done."""


class NullProgress:
    """Progress that shows nothing (the default of every engine)."""

    def stage(self, name: str, total: int | None = None) -> None:
        pass

    def advance(self, n: int = 1) -> None:
        pass


NO_PROGRESS = NullProgress()
