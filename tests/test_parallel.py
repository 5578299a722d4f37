"""Tasks of one run in a forked worker process: the same results as in sequence, bit for bit.

References: the sequential evaluation of the same functions (exact equality: each task runs the
same single-threaded code in either process), and the error contract (one line naming the
environment variable).
"""

from __future__ import annotations

import multiprocessing

import control
import numpy as np
import pytest

from inferctl._parallel import WORKERS_ENV, map_tasks, run_beside, worker_count
from inferctl.errors import DataError
from inferctl.lti.smith import hankel_singular_values


def _system(seed: int) -> tuple[control.StateSpace, np.ndarray]:
    """A seeded stable system and its Hankel singular values (a python-control result)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((6, 6))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    G = control.ss(A, rng.standard_normal((6, 2)), rng.standard_normal((1, 6)), 0.0, 1e-3)
    return G, hankel_singular_values(G)


def _fails(seed: int) -> int:
    if seed == 2:
        raise DataError(f"task {seed} refused")
    return seed


def test_map_tasks_equals_the_sequential_results_bit_for_bit() -> None:
    seeds = [1, 2, 3, 4, 5]
    par = map_tasks(_system, seeds, workers=2)
    seq = [_system(s) for s in seeds]
    for (Gp, hp), (Gs, hs) in zip(par, seq, strict=True):
        assert np.array_equal(hp, hs)
        assert np.array_equal(Gp.A, Gs.A) and np.array_equal(Gp.C, Gs.C)
        assert Gp.dt == Gs.dt


def test_run_beside_returns_both_results() -> None:
    (_, h), local = run_beside(_system, 7, lambda: "here", workers=2)
    assert local == "here"
    assert np.array_equal(h, _system(7)[1])


def test_a_task_error_is_raised_in_the_parent() -> None:
    with pytest.raises(DataError, match="task 2 refused"):
        map_tasks(_fails, [1, 2], workers=2)  # task 2 runs in the worker (odd index)


@pytest.mark.parametrize(("text", "n"), [("1", 1), ("2", 2), (" 3 ", 3)])
def test_worker_count_from_the_environment(monkeypatch: pytest.MonkeyPatch, text: str, n: int) -> None:
    monkeypatch.setenv(WORKERS_ENV, text)
    assert worker_count() == n


@pytest.mark.parametrize("text", ["0", "-1", "two"])
def test_a_bad_worker_count_names_the_variable(monkeypatch: pytest.MonkeyPatch, text: str) -> None:
    monkeypatch.setenv(WORKERS_ENV, text)
    with pytest.raises(DataError, match=WORKERS_ENV):
        worker_count()


def _in_a_daemon(q: multiprocessing.Queue[object]) -> None:
    q.put(map_tasks(_fails, [1, 3, 5], workers=2))


def test_a_daemonic_process_runs_the_tasks_in_order() -> None:
    # a dask worker is daemonic and may not fork children: the tasks must still run
    ctx = multiprocessing.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_in_a_daemon, args=(q,), daemon=True)
    p.start()
    got = q.get(timeout=60)
    p.join(timeout=60)
    assert got == [1, 3, 5]
