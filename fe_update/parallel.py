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

Inside one process, :func:`map_pieces` runs contiguous pieces of a batch (particles) on the
threads of the process's BLAS pool (:func:`blas_threads`): every core by default, one in a
joblib or Dask worker (both limit their workers' BLAS to their share of the cores), so the
two levels do not oversubscribe the machine. The region runs one BLAS thread per piece. The
pieces are cut by size alone (:func:`batch_pieces`), so the numbers are the same on any
number of threads.

Pointing it at a real cluster: start ``dask scheduler`` on one machine and ``dask worker
tcp://HOST:8786`` on the others (or use dask-jobqueue's ``SLURMCluster`` and pass its
``scheduler_address``), with this package importable on every worker; see the README.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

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


_BLAS: list = []
#: batch members per piece (:func:`batch_pieces`): fixed, so that what a piece decides for
#: itself (e.g. the particle pass's fall-back to the step loop for an ill-conditioned
#: vehicle) is the same on any number of threads
PIECE = 100


def blas_controller():
    """The process's BLAS thread-pool controller (threadpoolctl), inspected once (a fresh
    inspection of the loaded libraries costs milliseconds, more than a whole passage on the
    particle pass's fast path)."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())
    return _BLAS[0]


def blas_threads() -> int:
    """Threads for the pieces of a batch: the process's BLAS thread count now (all cores by
    default; 1 in a joblib or Dask worker and inside :func:`map_pieces`;
    ``OMP_NUM_THREADS=1`` makes it serial)."""
    counts = [lib["num_threads"] for lib in blas_controller().info()
              if lib.get("user_api") == "blas"]
    return max(1, min(counts)) if counts else 1


def batch_pieces(n_batch: int, per_pass: int) -> list[list[slice]]:
    """The passes of a batch of n_batch (``per_pass`` members each: the caller's memory
    bound), each cut into near-equal contiguous pieces of about :data:`PIECE` members. The
    cut depends on the sizes only, never on the threads."""
    passes = []
    for lo in range(0, n_batch, per_pass):
        hi = min(lo + per_pass, n_batch)
        n = max(1, round((hi - lo) / PIECE))
        edges = lo + (np.arange(n + 1) * (hi - lo)) // n
        passes.append([slice(int(a), int(b)) for a, b in itertools.pairwise(edges)])
    return passes


def map_pieces(fn: Callable, pieces: Sequence, threads: int) -> list:
    """``[fn(p) for p in pieces]`` on ``threads`` threads (serially for 1 thread or 1
    piece), with the BLAS pool limited to one thread for the whole region (and in each
    thread, for BLAS builds whose limit is per thread): fn's products then run one per
    piece (numpy's BLAS calls and compiled loops release the GIL), and a nested call sees
    one thread (:func:`blas_threads`) and stays serial. ``fn`` must not depend on the other
    pieces; the results are those of the serial loop, in order, and a piece's exception is
    raised here."""
    def one_thread(p):
        with blas_controller().limit(limits=1, user_api="blas"):
            return fn(p)

    with blas_controller().limit(limits=1, user_api="blas"):
        if threads > 1 and len(pieces) > 1:
            with ThreadPoolExecutor(min(threads, len(pieces))) as pool:
                return list(pool.map(one_thread, pieces))
        return [fn(p) for p in pieces]


def map_passes(fn: Callable, n_batch: int, per_pass: int | None = None) -> list:
    """``[fn(piece) ...]`` for the pieces of a batch of n_batch (:func:`batch_pieces`), the
    pieces of one pass side by side on the threads of the BLAS pool (:func:`map_pieces`),
    one pass after the other (so no more than ``per_pass`` members are in memory at once),
    in the pieces' order."""
    threads = blas_threads()
    return [out for pieces in batch_pieces(n_batch, per_pass or max(n_batch, 1))
            for out in map_pieces(fn, pieces, threads)]


def map_batch(fn: Callable, n_batch: int, per_pass: int | None = None) -> np.ndarray:
    """``fn(members)`` (members : a slice of the batch -> an array, batch axis first) over
    the pieces of the batch (:func:`map_passes`), joined along the batch axis."""
    if n_batch == 0:
        return fn(slice(0, 0))
    return np.concatenate(map_passes(fn, n_batch, per_pass))
