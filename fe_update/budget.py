"""Work budgets: estimate the memory and the steps of a job before it starts, refuse it past
a stated limit.

A job that would need more memory than the machine has, or days of time steps, is refused in
one line that gives the estimate, the limit and what to change, before any large allocation
or loop. The estimates are upper bounds calibrated on measured runs (each estimator says
which); they are meant to be within a factor of about three, never below.

Limits (``fe-update ... --max-memory-gb G --max-steps N`` change them for one run):

* :data:`DEFAULT_MEMORY_BYTES` = 4 GiB: the largest set of arrays a job holds at once
  (FE matrices and their factor, response histories, road grids, OMA matrices);
* :data:`DEFAULT_STEPS` = 1e9 passage steps: time steps × batch members (roughness samples,
  particles, grid cells), about 40 min of the batched VBI solver on one core.

Engines call :func:`require` with an :class:`Estimate`; the command layer sets the limits of
the run with :func:`limits`. A refusal is a :class:`BudgetError` (an InputError: exit code 2).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass

from fe_update.errors import InputError

#: default memory limit of one job, bytes
DEFAULT_MEMORY_BYTES = 4 * 2**30
#: default limit of time steps x batch members of one job
DEFAULT_STEPS = 1e9
#: bytes of one float64 value
FLOAT = 8


class BudgetError(InputError):
    """A job refused before it started because it would exceed a work limit; ``about``
    names the kind of input whose size it is ("model", "ambient", ...; see
    :attr:`Estimate.about`)."""

    def __init__(self, message: str, about: str = ""):
        super().__init__(message)
        self.about = about


@dataclass(frozen=True)
class Limits:
    """The limits of the current run."""

    memory_bytes: float = DEFAULT_MEMORY_BYTES
    steps: float = DEFAULT_STEPS


@dataclass(frozen=True)
class Estimate:
    """What a job will need.

    ``what`` names the job and its size (e.g. "FE modal analysis of 'x' (1,471 DOFs)"),
    ``memory_bytes`` the peak of the arrays it holds, ``steps`` its time steps × batch
    members (0: not a stepping job), ``hint`` the input that sets the size, ``about`` the
    kind of input file (the command layer names the file).
    """

    what: str
    memory_bytes: float
    steps: float = 0.0
    hint: str = ""
    #: the kind of input the size comes from ("model", "ambient", "scenario", "study")
    about: str = ""


_current = Limits()


def current() -> Limits:
    """The limits in force."""
    return _current


@contextlib.contextmanager
def limits(memory_gb: float | None = None, steps: float | None = None) -> Iterator[Limits]:
    """Set the limits for the block (None keeps the default); restored afterwards."""
    global _current
    previous = _current
    for name, value in (("--max-memory-gb", memory_gb), ("--max-steps", steps)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} {value}: expected a positive finite number")
    _current = Limits(
        memory_bytes=DEFAULT_MEMORY_BYTES if memory_gb is None else memory_gb * 2**30,
        steps=DEFAULT_STEPS if steps is None else float(steps))
    try:
        yield _current
    finally:
        _current = previous


def format_bytes(n: float) -> str:
    """``n`` bytes as "12.3 MiB", "4.0 GiB", "1.1 TiB"..."""
    for unit, size in (("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n / 2**10:.1f} KiB"


def format_count(n: float) -> str:
    return f"{n:,.0f}" if n < 1e15 else f"{n:.2e}"


def require(estimate: Estimate) -> Estimate:
    """Raise :class:`BudgetError` when ``estimate`` exceeds the current limits."""
    lim = _current
    hint = f"{estimate.hint}, or " if estimate.hint else ""
    if not estimate.memory_bytes <= lim.memory_bytes:  # also catches NaN
        raise BudgetError(
            f"{estimate.what}: needs about {format_bytes(estimate.memory_bytes)} of memory, "
            f"more than the limit of {format_bytes(lim.memory_bytes)}; refused before "
            f"starting ({hint}raise the limit with --max-memory-gb)", estimate.about)
    if not estimate.steps <= lim.steps:
        raise BudgetError(
            f"{estimate.what}: needs about {format_count(estimate.steps)} time steps x batch "
            f"members, more than the limit of {format_count(lim.steps)}; refused before "
            f"starting ({hint}raise the limit with --max-steps)", estimate.about)
    return estimate


def array_bytes(*shape: float, itemsize: int = FLOAT) -> float:
    """Bytes of an array of ``shape`` (floats: no overflow for absurd sizes)."""
    return float(math.prod(float(s) for s in shape)) * itemsize
