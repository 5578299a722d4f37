"""Suite-wide test settings.

Hypothesis runs derandomized (the same examples on every run and machine), so a CI result is
reproducible and a property failure can be replayed; no deadline, since a loaded 2-core CI
machine must not turn a correct but slow example into a failure (tests check correctness,
not speed).

Every test must leave the process's BLAS/OpenMP thread pools as it found them
(:func:`_blas_pools_unchanged`).  A pytest worker runs many test modules one after the other,
and the pipeline tests compare runs made in different workers to 1e-9 (the stage cache is
shared, ``tests/helpers/shared_cache.py``): a test that limited its worker's pools for good
(the doctest of ``apply_thread_policy`` did, with ``OPENBLAS_NUM_THREADS=2``) made the later
runs of that worker use another thread count than the other worker's, whose rounding differs
by up to 1.2e-7 in the D-K peaks (issue 16).
"""

import os
from collections.abc import Iterator

import numpy  # noqa: F401  (loads the BLAS whose pools are read below)
import pytest
from hypothesis import settings
from threadpoolctl import ThreadpoolController, threadpool_info

from inferctl._threads import THREAD_ENV_VARS

settings.register_profile("inferctl", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("inferctl")

# A test session started without a thread count in the environment (``pytest`` run directly,
# not ``scripts/test``): state the pools' present count there, so that the package's policy
# (``inferctl._threads``: the user's environment decides) leaves them as they are when a test
# runs the CLI in this process, instead of limiting them to one thread for the rest of the
# session.
if not any(k in os.environ for k in THREAD_ENV_VARS):
    _n = max([int(i["num_threads"]) for i in threadpool_info()] or [1])
    os.environ.update(dict.fromkeys(THREAD_ENV_VARS, str(_n)))


def _pools() -> tuple[tuple[str, int], ...]:
    """``(library file, threads)`` of every BLAS/OpenMP pool loaded in this process."""
    return tuple(sorted((i["filepath"], int(i["num_threads"])) for i in threadpool_info()))


@pytest.fixture(autouse=True)
def _blas_pools_unchanged() -> Iterator[None]:
    """Fail a test that changes the thread count of a pool loaded before it (and restore it)."""
    before = dict(_pools())
    yield
    changed = {path: (n, m) for path, m in _pools() if path in before and (n := before[path]) != m}
    if changed:
        ctl = ThreadpoolController()
        for path, (n, _) in changed.items():
            ctl.select(filepath=path).limit(limits=n)
        pytest.fail("the test changed this process's thread pools (file: threads before, after): "
                    f"{changed}; later tests in this worker would round differently", pytrace=False)
