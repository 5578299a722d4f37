"""The thread policy (``inferctl._threads``): one BLAS thread per process unless the user chose.

Reference: threadpoolctl's own report of the OpenBLAS pool (``threadpool_info()``, which asks
the loaded library through ``openblas_get_num_threads``), in fresh interpreters whose
environment the test controls.  OpenBLAS caps a requested count at the number of CPUs the
process may use (``sched_getaffinity``), so "2 threads" is expected as ``min(2, n_cpus)``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from inferctl._threads import (
    THREAD_ENV_VARS,
    ThreadPolicy,
    apply_thread_policy,
    blas_threads,
    parse_thread_count,
    resolve_thread_policy,
)

SRC = Path(__file__).resolve().parents[1] / "src"
N_CPUS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1

_PROBE = """
import json, sys
{before}
from threadpoolctl import threadpool_info
import numpy as np
np.linalg.qr(np.ones((64, 8)))  # the pool is live
pools = [p for p in threadpool_info() if p["internal_api"] == "openblas"]
print(json.dumps({{"openblas": [p["num_threads"] for p in pools],
                   "env": {{k: __import__("os").environ.get(k) for k in {vars!r}}}}}))
"""


def _probe(before: str, env_extra: dict[str, str]) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_ENV_VARS}
    env.update(env_extra)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    code = _PROBE.format(before=before, vars=THREAD_ENV_VARS)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=120)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    if not res["openblas"]:
        pytest.skip("numpy is not linked against OpenBLAS here")
    return res


def test_default_is_one_thread_before_numpy_loads():
    """The CLI's order: the policy first, then numpy; OpenBLAS starts with one thread."""
    res = _probe("from inferctl._threads import apply_thread_policy; apply_thread_policy()", {})
    assert res["openblas"] == [1]
    assert res["env"] == dict.fromkeys(THREAD_ENV_VARS, "1")


def test_default_limits_an_already_loaded_blas():
    """A library user who imported numpy first: threadpoolctl limits the loaded pool to 1."""
    res = _probe("import numpy\nfrom inferctl._threads import apply_thread_policy\n"
                 "apply_thread_policy()", {})
    assert res["openblas"] == [1]


def test_user_environment_is_respected():
    """OPENBLAS_NUM_THREADS=2 set by the user: the policy leaves it (and OMP/MKL) alone."""
    res = _probe("from inferctl._threads import apply_thread_policy\n"
                 "assert apply_thread_policy().source == 'environment'",
                 {"OPENBLAS_NUM_THREADS": "2"})
    assert res["openblas"] == [min(2, N_CPUS)]
    assert res["env"] == {"OMP_NUM_THREADS": None, "OPENBLAS_NUM_THREADS": "2", "MKL_NUM_THREADS": None}


def test_explicit_count_wins_over_the_environment():
    """--blas-threads 2 (``threads=2``) over the user's OMP_NUM_THREADS=1."""
    res = _probe("from inferctl._threads import apply_thread_policy; apply_thread_policy(2)",
                 {"OMP_NUM_THREADS": "1"})
    assert res["openblas"] == [min(2, N_CPUS)]
    assert res["env"] == dict.fromkeys(THREAD_ENV_VARS, "2")


def test_the_cli_applies_the_policy():
    """``inferctl twin`` without any thread variable: every OpenBLAS loaded (numpy's, scipy's) has one."""
    before = ("import inferctl.cli.main as cli\n"
              "cli._HANDLERS['twin'] = lambda args: 0\n"
              "assert cli.main(['twin']) == 0\n")
    pools = _probe(before, {})["openblas"]
    assert pools == [1] * len(pools)


def test_resolve_and_parse():
    """The precedence, on explicit environments (no process state involved)."""
    assert resolve_thread_policy(environ={}) == ThreadPolicy(1, "default")
    assert resolve_thread_policy(environ={"MKL_NUM_THREADS": "3"}) == ThreadPolicy(None, "environment")
    assert resolve_thread_policy(environ={"OMP_NUM_THREADS": ""}) == ThreadPolicy(1, "default")
    assert resolve_thread_policy(4, environ={"OMP_NUM_THREADS": "1"}) == ThreadPolicy(4, "option")
    assert ThreadPolicy(None, "environment").env() == {}
    env: dict[str, str] = {"OMP_NUM_THREADS": "3"}
    assert apply_thread_policy(environ=env).threads is None
    assert env == {"OMP_NUM_THREADS": "3"}
    assert parse_thread_count("8") == 8
    for bad in ("0", "-1", "two", "1.5", "100000", True):
        with pytest.raises(ValueError, match="BLAS thread count"):
            parse_thread_count(bad)


def test_blas_threads_restores_the_pool():
    """The context manager limits inside the block and restores the previous count after."""
    def counts() -> list[int]:
        return [p["num_threads"] for p in threadpool_info() if p["internal_api"] == "openblas"]

    np.linalg.qr(np.ones((64, 8)))
    if not counts():
        pytest.skip("numpy is not linked against OpenBLAS here")
    with threadpool_limits(limits=2, user_api="blas"):
        before = counts()
        # a pool may be capped below 2 (a single-threaded OpenBLAS build bundled by a package):
        # the limit can lower it, never raise it
        assert all(1 <= c <= min(2, N_CPUS) for c in before)
        with blas_threads(1) as policy:
            assert policy == ThreadPolicy(1, "option")
            assert counts() == [1] * len(before)
        assert counts() == before
