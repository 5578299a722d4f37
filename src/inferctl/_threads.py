"""Thread policy: one BLAS/OpenMP thread per process unless the user chose otherwise.

inferctl solves many small dense problems (least-squares fits of a few hundred columns,
Hamiltonian and Riccati eigenproblems of tens of states, 2x2 modal steps in the twin's
kernel).  A threaded BLAS gains nothing on them and, on a machine whose cores are busy,
loses a great deal: its threads spin waiting for each other.  On a loaded 2-core machine the
control-relevant identification took 430 s with OpenBLAS's default threads against 16-30 s
with one (issue 18; docs/threads.md has the measurements).  The package therefore owns the
policy; it does not rely on a wrapper script.

The number of threads per process is, in order of precedence:

1. an explicit count (``inferctl ... --blas-threads N``, or ``threads=N`` below);
2. the user's environment: if any of :data:`THREAD_ENV_VARS` is set, it is left alone and
   the libraries read it themselves;
3. otherwise one thread.

Two mechanisms apply it.  Environment variables, set before numpy/scipy load their BLAS (the
CLI sets them first thing) and inherited by child processes such as Dask workers; and
`threadpoolctl <https://github.com/joblib/threadpoolctl>`_ at run time, for libraries already
loaded (a library user who imported numpy before inferctl).

Library use::

    import inferctl as ic
    ic.apply_thread_policy()          # for the rest of the process (returns the policy)
    with ic.blas_threads(1):          # or only for a block, restored afterwards
        ic.run_pipeline(ic.load_config(), "out")

This module does not import numpy (threadpoolctl does not either): the CLI calls it before
the numerical stack is loaded.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, MutableMapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from threadpoolctl import threadpool_limits

__all__ = ["THREAD_ENV_VARS", "ThreadPolicy", "apply_thread_policy", "blas_threads",
           "parse_thread_count", "resolve_thread_policy"]

#: Environment variables that choose the thread count of OpenMP, OpenBLAS and MKL; a user who
#: sets any of them has chosen, and the policy leaves the environment as it is.
THREAD_ENV_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: Upper bound of an explicit thread count (a typo such as 1000 is an error, not a fork bomb).
MAX_THREADS = 1024


@dataclass(frozen=True)
class ThreadPolicy:
    """The thread count a process runs its BLAS/OpenMP pools with, and who chose it.

    Attributes
    ----------
    threads : int or None
        Threads per pool; ``None`` when the user's environment decides (see ``source``).
    source : str
        ``"option"`` (an explicit count), ``"environment"`` (the user set one of
        :data:`THREAD_ENV_VARS`: ``threads`` is ``None``) or ``"default"`` (one thread).
    """

    threads: int | None
    source: str

    def env(self) -> dict[str, str]:
        """Environment variables that carry this policy to a process not yet started.

        Returns
        -------
        dict
            Each of :data:`THREAD_ENV_VARS` set to ``threads``; empty when the user's
            environment decides (a child inherits it).
        """
        if self.threads is None:
            return {}
        return dict.fromkeys(THREAD_ENV_VARS, str(self.threads))

    def describe(self) -> str:
        """One line for logs, e.g. ``"BLAS threads: 1 (default)"``.

        Returns
        -------
        str
            The count and its source.
        """
        if self.threads is None:
            return "BLAS threads: from the environment (" + ", ".join(
                f"{k}={os.environ[k]}" for k in THREAD_ENV_VARS if k in os.environ) + ")"
        return f"BLAS threads: {self.threads} ({self.source})"


def parse_thread_count(text: str | int) -> int:
    """Parse an explicit thread count, an integer in ``[1, MAX_THREADS]``.

    Parameters
    ----------
    text : str or int
        The count (e.g. the value of ``--blas-threads``).

    Returns
    -------
    int
        The count.

    Raises
    ------
    ValueError
        With a one-line message if ``text`` is not such an integer.
    """
    try:
        n = int(text, 10) if isinstance(text, str) else int(text)
    except (TypeError, ValueError):
        n = 0
    if isinstance(text, bool) or not 1 <= n <= MAX_THREADS:
        raise ValueError(f"the BLAS thread count must be an integer from 1 to {MAX_THREADS}, "
                         f"not {text!r}; fix: e.g. --blas-threads 1")
    return n


def resolve_thread_policy(threads: int | None = None,
                          environ: Mapping[str, str] | None = None) -> ThreadPolicy:
    """Decide the thread count: explicit count, else the user's environment, else one.

    Parameters
    ----------
    threads : int, optional
        An explicit count (validated with :func:`parse_thread_count`).
    environ : Mapping, optional
        The environment to look at (default ``os.environ``).

    Returns
    -------
    ThreadPolicy
        The decision.
    """
    env = os.environ if environ is None else environ
    if threads is not None:
        return ThreadPolicy(parse_thread_count(threads), "option")
    if any(env.get(k, "").strip() for k in THREAD_ENV_VARS):
        return ThreadPolicy(None, "environment")
    return ThreadPolicy(1, "default")


def _limit_loaded_pools(n: int) -> Any:
    """Limit the BLAS/OpenMP pools already loaded in this process to ``n`` threads."""
    return threadpool_limits(limits=n)


def apply_thread_policy(threads: int | None = None, *,
                        environ: MutableMapping[str, str] | None = None) -> ThreadPolicy:
    """Apply the policy to this process (and, through the environment, its children).

    Sets :data:`THREAD_ENV_VARS` (so BLAS libraries loaded later and child processes start
    with the count) and limits the pools already loaded with threadpoolctl.  When the user's
    environment decides, nothing is changed.

    Parameters
    ----------
    threads : int, optional
        An explicit count; default: the user's environment if it sets one, else 1.
    environ : MutableMapping, optional
        The environment to read and update (default ``os.environ``).

    Returns
    -------
    ThreadPolicy
        What was applied.

    Examples
    --------
    The first call below would limit this process's BLAS pools to one thread, for good; an
    example that runs (a doctest in the test suite) must not, so it shows the policy that
    would be applied (:func:`resolve_thread_policy`) and a call that changes nothing:

    >>> resolve_thread_policy(None, {}).env()["OPENBLAS_NUM_THREADS"]  # apply_thread_policy()
    '1'
    >>> apply_thread_policy(environ={"OMP_NUM_THREADS": "4"}).source   # the user's choice
    'environment'
    """
    env = os.environ if environ is None else environ
    policy = resolve_thread_policy(threads, env)
    env.update(policy.env())
    if policy.threads is not None:
        _limit_loaded_pools(policy.threads)
    return policy


@contextmanager
def blas_threads(threads: int | None = 1) -> Iterator[ThreadPolicy]:
    """Limit the loaded BLAS/OpenMP pools for the duration of a block, then restore them.

    Parameters
    ----------
    threads : int or None
        Threads per pool (default 1); ``None`` applies the policy of
        :func:`resolve_thread_policy` (the user's environment if it sets a count, else 1).

    Yields
    ------
    ThreadPolicy
        The policy in force inside the block.

    Examples
    --------
    >>> with blas_threads(1) as policy:
    ...     policy.threads
    1
    """
    policy = resolve_thread_policy(threads)
    limits = _limit_loaded_pools(policy.threads) if policy.threads is not None else None
    try:
        yield policy
    finally:
        if limits is not None:
            limits.restore_original_limits()
