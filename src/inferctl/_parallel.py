"""Independent steps of one run on the machine's cores: one task in a forked process beside this one.

The main job's robust stage has independent pieces of work: the D-K iterations of ``K4_RP``
and ``K9_RP`` with their reductions, and the certificates of the worst cases of the controllers
of Table 7.1.  On two cores, :func:`run_beside` runs one of two such pieces in a forked worker
process while this process runs the other (with its progress reports), and :func:`map_tasks`
spreads a list of tasks the same way.  Each task runs the same code, single-threaded BLAS
included, as it would in sequence, so the results are the same bit for bit; only the wall time
changes.

The number of processes is ``INFERCTL_WORKERS`` if set (``1`` runs everything in this process,
in order), else ``min(2, cores)``.  Forking needs the ``fork`` start method (Linux and other
POSIX systems) and a process that may have children (not a daemonic one, such as a dask worker
of a sweep, which already runs one whole run per core); otherwise the tasks run in order here.
A task sent to the worker must be a module-level function; its argument and result travel
pickled by :mod:`inferctl._pickling` (python-control systems by their matrices), and its
exception is raised here.  Uses the
standard library's :mod:`concurrent.futures`; dask (:mod:`inferctl.pipeline.sweep`) is for
sweeps of whole runs.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, TypeVar

from inferctl._pickling import dumps
from inferctl.errors import DataError

__all__ = ["WORKERS_ENV", "map_tasks", "run_beside", "worker_count"]

#: environment variable with the number of processes of one run (``1``: no worker process)
WORKERS_ENV = "INFERCTL_WORKERS"

A = TypeVar("A")
R = TypeVar("R")
S = TypeVar("S")


def worker_count() -> int:
    """Return the number of processes a run may use: ``INFERCTL_WORKERS``, else ``min(2, cores)``.

    Raises
    ------
    DataError
        ``INFERCTL_WORKERS`` is not a positive integer.
    """
    text = os.environ.get(WORKERS_ENV, "").strip()
    if not text:
        return max(1, min(2, os.cpu_count() or 1))
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise DataError(f"{WORKERS_ENV}={text!r} is not a positive integer; set it to 1 (one "
                          "process) or 2 (one worker process beside the run), or unset it")
    return n


def _can_fork() -> bool:
    # a daemonic process (a dask worker of `inferctl sweep`) may not have children: the sweep
    # already runs one variant per core, so its tasks run in order there
    return ("fork" in multiprocessing.get_all_start_methods()
            and not multiprocessing.current_process().daemon)


def _call(payload: bytes) -> bytes:
    """Run a pickled ``(fn, arg)`` in the worker; return the pickled result."""
    fn, arg = pickle.loads(payload)  # our own bytes, from the parent process
    return dumps(fn(arg))


def _submit(ex: ProcessPoolExecutor, fn: Callable[[A], R], arg: A) -> Future[bytes]:
    # python-control systems travel by their matrices (inferctl._pickling)
    return ex.submit(_call, dumps((fn, arg)))


def _result(fut: Future[bytes]) -> Any:
    return pickle.loads(fut.result())  # our own bytes, from the worker


def run_beside(remote: Callable[[A], R], arg: A, local: Callable[[], S], *,
               workers: int | None = None) -> tuple[R, S]:
    """Run ``remote(arg)`` in a forked worker process while this process runs ``local()``.

    Parameters
    ----------
    remote : callable
        Module-level function (picklable); its result must be picklable.
    arg : object
        Its argument (picklable).
    local : callable
        Runs here (may be a closure, may report progress).
    workers : int, optional
        Processes to use (default :func:`worker_count`); with 1, or without ``fork``, both
        run here, ``local`` first.

    Returns
    -------
    tuple
        ``(remote(arg), local())``.
    """
    n = worker_count() if workers is None else workers
    if n <= 1 or not _can_fork():
        here = local()
        return remote(arg), here
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork")) as ex:
        fut = _submit(ex, remote, arg)
        here = local()
        return _result(fut), here


def map_tasks(fn: Callable[[A], R], items: Sequence[A], *, workers: int | None = None) -> list[R]:
    """Return ``[fn(x) for x in items]``, with every other item run in a forked worker process.

    Parameters
    ----------
    fn : callable
        Module-level function (picklable).
    items : sequence
        Its arguments (picklable), in an order that alternates long and short tasks for balance.
    workers : int, optional
        Processes to use (default :func:`worker_count`).

    Returns
    -------
    list
        The results in the order of ``items``.
    """
    n = worker_count() if workers is None else workers
    if n <= 1 or len(items) <= 1 or not _can_fork():
        return [fn(x) for x in items]
    mine = range(0, len(items), n)
    with ProcessPoolExecutor(max_workers=n - 1, mp_context=multiprocessing.get_context("fork")) as ex:
        futs = {i: _submit(ex, fn, items[i]) for i in range(len(items)) if i % n}
        here = {i: fn(items[i]) for i in mine}
        return [here[i] if i in here else _result(futs[i]) for i in range(len(items))]
