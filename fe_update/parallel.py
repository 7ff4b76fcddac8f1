"""Where the independent units of a run execute: here, in local worker processes, or on a
Dask cluster.

The units (the CCD design points of an update, the cells of a DAF study, the runs of a
workbook's identification) are pure functions of their arguments and seeds, so where they run
changes no number. :func:`map_units` applies one function to every unit and returns the
results in the units' order:

- serially in this process (the default);
- in ``jobs`` local worker processes (joblib, loky backend);
- on a Dask distributed cluster when a scheduler address is given (``--scheduler ADDRESS`` or
  the environment variable :data:`SCHEDULER_ENV`): one future per unit (``client.map``), the
  progress advancing as futures complete (``distributed.as_completed``). A worker that dies
  loses its tasks; the scheduler runs them again on the other workers (Dask's
  ``distributed.scheduler.allowed-failures``), and a unit that raised is retried ``retries``
  times, so a study still completes with the same numbers.

Pointing it at a real cluster: start ``dask scheduler`` on one machine and ``dask worker
tcp://HOST:8786`` on the others (or use dask-jobqueue's ``SLURMCluster`` and pass its
``scheduler_address``), with this package importable on every worker; see the README.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from fe_update.errors import InputError
from fe_update.progress import NO_PROGRESS

#: environment variable holding the address of a Dask scheduler (tcp://host:8786)
SCHEDULER_ENV = "FE_UPDATE_SCHEDULER"
#: attempts of a unit that raised on a worker, beyond the first
RETRIES = 2


def scheduler_address(option: str | None = None) -> str | None:
    """The Dask scheduler to use: the command-line value, else ``$FE_UPDATE_SCHEDULER``,
    else None (no cluster). An empty string means none."""
    value = option if option is not None else os.environ.get(SCHEDULER_ENV)
    return value or None


def map_units(fn: Callable, units: Sequence, *, shared=None, jobs: int = 1,
              scheduler: str | None = None, progress=None, retries: int = RETRIES) -> list:
    """``[fn(shared, u) for u in units]`` computed serially, in ``jobs`` processes (jobs > 1
    or -1: all cores) or on the Dask cluster at ``scheduler`` (``shared`` is sent to every
    worker once); ``progress`` (a :class:`fe_update.progress.Progress`) hears one
    ``advance`` per finished unit."""
    progress = progress or NO_PROGRESS
    units = list(units)
    if scheduler:
        return _dask_map(fn, shared, units, scheduler, progress, retries)
    if jobs == 1 or len(units) <= 1:
        out = []
        for u in units:
            out.append(fn(shared, u))
            progress.advance()
        return out
    from joblib import Parallel, delayed

    out = []
    runner = Parallel(n_jobs=jobs, return_as="generator")
    for result in runner(delayed(fn)(shared, u) for u in units):
        out.append(result)
        progress.advance()
    return out


def _dask_map(fn: Callable, shared, units: list, address: str, progress, retries: int) -> list:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - dask is a declared dependency
        raise InputError("--scheduler needs dask.distributed: pip install "
                         "'dask[distributed]'") from exc
    try:
        client = Client(address, set_as_default=False, timeout="20s")
    except OSError as exc:
        raise InputError(f"scheduler {address!r}: cannot connect ({exc}); expected the "
                         f"address of a running Dask scheduler, e.g. tcp://host:8786") from None
    with client:
        data = client.scatter(shared, broadcast=True, hash=False)
        futures = client.map(fn, [data] * len(units), units, pure=False, retries=retries)
        for _ in as_completed(futures, loop=client.loop):
            progress.advance()
        return client.gather(futures)
