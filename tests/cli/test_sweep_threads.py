"""The sweep's workers run with the thread policy; its progress is timestamped lines off a terminal.

References: the OpenBLAS pool of a worker process as threadpoolctl reports it (OpenBLAS caps a
count at the CPUs available, hence ``min(2, n_cpus)``), and the line format of
:func:`inferctl.pipeline.progress.log_line` (``YYYY-MM-DDTHH:MM:SSZ  text``).
"""

from __future__ import annotations

import io
import os
import re

import dask
import pytest
from dask.distributed import LocalCluster

from inferctl._threads import THREAD_ENV_VARS, ThreadPolicy
from inferctl.pipeline import sweep
from inferctl.pipeline.progress import CountProgress
from inferctl.pipeline.sweep import SweepOptions, worker_env

N_CPUS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
# evaluated in the worker (``eval`` pickles by reference, a test function would not be importable)
_PROBE = ("[p['num_threads'] for p in __import__('threadpoolctl').threadpool_info() "
          "if __import__('numpy') is not None and p['internal_api'] == 'openblas']")
_ENV = "{k: __import__('os').environ.get(k) for k in " + repr(THREAD_ENV_VARS) + "}"


def _worker_report(client) -> tuple[list[int], dict]:
    pools = client.submit(eval, _PROBE, pure=False).result(timeout=120)
    env = client.submit(eval, _ENV, pure=False).result(timeout=120)
    if not pools:
        pytest.skip("numpy is not linked against OpenBLAS here")
    return pools, env


@pytest.fixture
def no_thread_env(monkeypatch):
    for k in THREAD_ENV_VARS:
        monkeypatch.delenv(k, raising=False)


def test_local_workers_default_to_one_thread(no_thread_env):
    """No thread variable anywhere: the local workers get the policy's environment, 1 thread."""
    client, cluster = sweep._client(SweepOptions(n_workers=1))
    try:
        pools, env = _worker_report(client)
    finally:
        client.close()
        cluster.close()
    assert pools == [1] * len(pools)
    assert env == dict.fromkeys(THREAD_ENV_VARS, "1")


def test_explicit_count_reaches_the_workers(no_thread_env):
    """``--blas-threads 2``: the local workers run with 2 (capped at the CPUs)."""
    client, cluster = sweep._client(SweepOptions(n_workers=1, blas_threads=2))
    try:
        pools, env = _worker_report(client)
    finally:
        client.close()
        cluster.close()
    assert pools == [min(2, N_CPUS)] * len(pools)
    assert env == dict.fromkeys(THREAD_ENV_VARS, "2")


def test_plugin_limits_workers_of_an_existing_cluster(no_thread_env):
    """A cluster started elsewhere, its workers without thread variables: the plugin limits them."""
    with dask.config.set({"distributed.nanny.pre-spawn-environ": {}}):
        external = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                dashboard_address=None)
    try:
        client, none = sweep._client(SweepOptions(scheduler=external.scheduler_address))
        assert none is None
        try:
            pools, _ = _worker_report(client)
        finally:
            client.close()
    finally:
        external.close()
    assert pools == [1] * len(pools)


def test_worker_env_respects_the_user():
    """With the user's own variables the workers inherit them: only the backend is set."""
    assert worker_env(ThreadPolicy(None, "environment")) == {"MPLBACKEND": "Agg"}
    assert worker_env(ThreadPolicy(1, "default"))["OPENBLAS_NUM_THREADS"] == "1"


def test_count_progress_off_a_terminal_is_timestamped_lines():
    """A StringIO is no terminal: one line at the start, one per variant, one at the end."""
    out = io.StringIO()
    with CountProgress("sweep demo", total=3, completed=1, stream=out) as bar:
        bar.advance("variant a: ok")
        bar.advance("variant b: error")
    lines = out.getvalue().splitlines()
    stamp = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ  "
    assert all(re.match(stamp, line) for line in lines), lines
    texts = [re.sub(stamp, "", line) for line in lines]
    assert texts[:3] == ["sweep demo: started, 1/3 already done", "sweep demo: 2/3 done (variant a: ok)",
                         "sweep demo: 3/3 done (variant b: error)"]
    assert re.fullmatch(r"sweep demo: done in \d+\.\d s \(3/3\)", texts[3])
    assert len(texts) == 4
    quiet = io.StringIO()
    with CountProgress("x", total=1, enabled=False, stream=quiet) as bar:
        bar.advance()
    assert quiet.getvalue() == ""
