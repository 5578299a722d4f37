"""``inferctl sweep``: variants of the run, each the normal pipeline, in parallel on Dask.

Every variant of a :class:`~inferctl.pipeline.sweep_spec.SweepSpec` runs
:func:`~inferctl.pipeline.run.run_pipeline` in its own folder ``OUT/variants/NAME`` (its own
report, ``results.json`` and cache) as one task of a ``dask.distributed`` cluster: a
``LocalCluster`` of single-threaded worker processes by default, or an existing scheduler
(``--scheduler tcp://host:8786``; on SLURM/PBS start one with ``dask-jobqueue``, see
docs/SWEEP.md).  A failing variant is recorded (its error in ``variant.json`` and the
summary) and never stops the sweep; finished variants are skipped when the sweep is run
again.  The summary table (:func:`summary_row`) is written as CSV and Parquet, and a report
page with the sweep's figures (:mod:`inferctl.pipeline.sweep_report`).
"""

from __future__ import annotations

import json
import logging
import math
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dask
from dask.distributed import Client, LocalCluster, as_completed
from distributed.diagnostics.plugin import WorkerPlugin

from inferctl._io import atomic_write_json
from inferctl._paths import as_number as _num
from inferctl._paths import get_path as _get
from inferctl._threads import ThreadPolicy, apply_thread_policy, resolve_thread_policy
from inferctl.design.names import ControllerName as Ctrl
from inferctl.pipeline.config import load_config
from inferctl.pipeline.progress import CountProgress
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.sweep_report import robust_row, write_summary
from inferctl.pipeline.sweep_spec import SweepSpec, Variant, nested_overrides

__all__ = ["SweepOptions", "SweepResult", "run_sweep"]

_STATUS = "variant.json"
#: Environment of the local workers besides the thread policy's variables.
_WORKER_ENV = {"MPLBACKEND": "Agg"}
#: Dask settings of the local workers, measured with ``benchmarks/bench_sweep.py`` (two 300 s
#: variants on two cores: 37 s and 28 s a variant on default workers, 28.5 s and 22.6 s with
#: these, 27.0 s and 21.5 s as two plain processes).  Distributed's default worker environment
#: sets ``MALLOC_TRIM_THRESHOLD_``, which switches off glibc's dynamic mmap threshold, so every
#: large numpy temporary becomes a fresh mmap with zeroed pages; its statistical profiler
#: (every 10 ms) and the 100 ms monitors take the GIL from the variant's thread.  The variants
#: are long CPU-bound tasks: none of these is needed.
_WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                  "distributed.worker.profile.interval": "1000s",
                  "distributed.worker.profile.cycle": "2000s",
                  "distributed.admin.system-monitor.interval": "10s",
                  "distributed.worker.memory.monitor-interval": "10s",
                  "distributed.admin.tick.interval": "1s"}


@dataclass(frozen=True)
class SweepOptions:
    """How a sweep runs.

    Attributes
    ----------
    scheduler : str or None
        Address of an existing Dask scheduler; ``None`` starts a ``LocalCluster``.
    n_workers : int
        Workers of the local cluster (one thread each).
    resume : bool
        Skip variants whose ``variant.json`` says they finished (ok or error).
    retry_failed : bool
        With ``resume``, run the variants that failed again.
    use_cache : bool
        Let each variant reuse its own stage cache.
    until : str or None
        Last stage of every variant's pipeline.
    progress : bool
        Progress over the variants on stderr (a bar on a terminal, timestamped lines otherwise).
    blas_threads : int or None
        BLAS/OpenMP threads per worker; ``None``: the thread policy (the user's
        ``OMP_NUM_THREADS``/``OPENBLAS_NUM_THREADS``/``MKL_NUM_THREADS`` if set, else 1).
    """

    scheduler: str | None = None
    n_workers: int = 2
    resume: bool = True
    retry_failed: bool = False
    use_cache: bool = True
    until: str | None = None
    progress: bool = True
    blas_threads: int | None = None


class ThreadPolicyPlugin(WorkerPlugin):
    """Apply the thread policy in every worker process when it joins (any cluster).

    Parameters
    ----------
    threads : int or None
        An explicit count; ``None`` resolves the policy in the worker's own environment (its
        ``OMP_NUM_THREADS`` etc. if set, else one thread).
    """

    name = "inferctl-thread-policy"

    def __init__(self, threads: int | None = None) -> None:
        self.threads = threads

    def setup(self, worker: Any) -> None:
        """Limit the worker's BLAS/OpenMP pools (threadpoolctl) and set its environment.

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused).
        """
        apply_thread_policy(self.threads)


def worker_env(policy: ThreadPolicy) -> dict[str, str]:
    """Environment of the local workers: the thread policy's variables and a headless backend.

    Parameters
    ----------
    policy : ThreadPolicy
        The policy (:func:`~inferctl._threads.resolve_thread_policy`).

    Returns
    -------
    dict
        Variables to set in each worker before it starts; with a policy from the user's
        environment, only the backend (the workers inherit the user's variables).
    """
    return {**policy.env(), **_WORKER_ENV}


@dataclass(frozen=True)
class SweepResult:
    """Outputs of :func:`run_sweep`.

    Attributes
    ----------
    rows : tuple of dict
        One summary row per variant, in the sweep's order.
    csv_path, parquet_path, report_path : Path
        The summary table and the report page.
    skipped : tuple of str
        Variants skipped as already finished.
    elapsed_s : float
        Wall time of the sweep.
    """

    rows: tuple[dict[str, Any], ...]
    csv_path: Path
    parquet_path: Path
    report_path: Path
    skipped: tuple[str, ...]
    elapsed_s: float



def summary_row(results: Mapping[str, Any]) -> dict[str, Any]:
    """Return the sweep's figures of merit from one variant's ``results.json``.

    Parameters
    ----------
    results : Mapping
        The parsed ``results.json``.

    Returns
    -------
    dict
        ``ratio_truth`` (J9(K4_NP)/J9(K9_NP) on the truth), ``j9_over_best`` (J9(truth, K9_NP)
        / best achievable), ``order``, ``hinf_fit_error``, the ``K_exp`` margins on the
        identification FRF (``gm_db``, ``pm_deg``, ``max_s_db``), the ``K_exp`` safety record
        (``kexp_gain_factor``, ``kexp_corners_adapted``, ``measured_delay_samples``), and the
        warning codes; NaN where the run did not get that far.
    """
    j9 = _num(_get(results, "nominal", "J_truth", Ctrl.K9_NP, "J9"))
    best = _num(_get(results, "best_achievable", "J9_truth"))
    m = _get(results, "kexp", "margins") or {}
    warns = results.get("warnings") or []
    codes = sorted({str(w.get("code")) for w in warns if isinstance(w, Mapping)})
    return {
        "ratio_truth": _num(_get(results, "nominal", "ratio_truth")),
        "ratio_model": _num(_get(results, "nominal", "ratio_model")),
        "j9_over_best": j9 / best if best > 0 else math.nan,
        "order": _num(_get(results, "identification", "order")),
        "hinf_fit_error": _num(_get(results, "identification", "hinf_fit_error")),
        "gm_db": _num(m.get("gain_margin_db")),
        "pm_deg": _num(m.get("phase_margin_deg")),
        "max_s_db": _num(m.get("modulus_margin_db")),
        "kexp_gain_factor": _num(_get(results, "kexp", "safety", "gain_factor")),
        "kexp_corners_adapted": bool(_get(results, "kexp", "safety", "corners_adapted")),
        "measured_delay_samples": _num(_get(results, "kexp", "safety", "measured_delay_samples")),
        "warnings": ",".join(codes),
        **robust_row(results),
    }


def run_variant(name: str, overrides: dict[str, Any], config_path: str | None, out_dir: str,
                use_cache: bool = True, until: str | None = None) -> dict[str, Any]:
    """Run one variant (the normal pipeline) and record its outcome; never raises.

    Parameters
    ----------
    name : str
        Variant name.
    overrides : dict
        Dotted configuration keys of the variant.
    config_path : str or None
        Base configuration file.
    out_dir : str
        The variant's output folder.
    use_cache : bool
        Reuse the variant's stage cache.
    until : str or None
        Last stage.

    Returns
    -------
    dict
        ``name``, ``status`` (``"ok"`` or ``"error"``), ``error``, ``elapsed_s`` and the
        :func:`summary_row` fields; also written to ``out_dir/variant.json``.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    row: dict[str, Any] = {"name": name, "status": "ok", "error": ""}
    try:
        cfg = load_config(config_path, overrides=nested_overrides(overrides))
        res = run_pipeline(cfg, out, use_cache=use_cache, progress=False, until=until)
        row.update(summary_row(json.loads(res.results_path.read_text(encoding="utf-8"))))
    except Exception as exc:  # noqa: BLE001 - a sweep records every failure of a variant
        row.update(status="error", error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=6))
    row["elapsed_s"] = time.perf_counter() - t0
    row["overrides"] = overrides
    atomic_write_json(out / _STATUS, row)
    return row


def _finished(path: Path, v: Variant, retry_failed: bool) -> dict[str, Any] | None:
    f = path / _STATUS
    if not f.is_file():
        return None
    try:
        row = json.loads(f.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if row.get("overrides") != v.overrides or (retry_failed and row.get("status") != "ok"):
        return None
    return dict(row)


def _client(opts: SweepOptions) -> tuple[Client, LocalCluster | None]:
    plugin = ThreadPolicyPlugin(opts.blas_threads)
    if opts.scheduler:
        client = Client(opts.scheduler)
        client.register_plugin(plugin)
        return client, None
    env = worker_env(resolve_thread_policy(opts.blas_threads))
    # pre-spawn-environ: set before the worker process imports anything (BLAS loads with it)
    with dask.config.set({**_WORKER_CONFIG, "distributed.nanny.pre-spawn-environ": env}):
        cluster = LocalCluster(n_workers=max(1, int(opts.n_workers)), threads_per_worker=1,
                               processes=True, dashboard_address=None, env=env,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        client.register_plugin(plugin)
        return client, cluster


def run_sweep(spec: SweepSpec, out_dir: str | Path, options: SweepOptions | None = None, *,
              on_row: Callable[[dict[str, Any]], None] | None = None) -> SweepResult:
    """Run every variant of a sweep on a Dask cluster and write the summary and its report.

    Parameters
    ----------
    spec : SweepSpec
        The sweep (:func:`~inferctl.pipeline.sweep_spec.load_sweep`).
    out_dir : str or Path
        Output folder: ``variants/NAME/`` per variant, ``summary.csv``, ``summary.parquet``,
        ``sweep.html``.
    options : SweepOptions, optional
        Cluster, resume and progress options.
    on_row : callable, optional
        Called with each finished variant's row.

    Returns
    -------
    SweepResult
        Rows, paths, skipped variants and wall time.
    """
    opts = options or SweepOptions()
    t0 = time.perf_counter()
    out = Path(out_dir)
    vdir = out / "variants"
    vdir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict[str, Any]] = {}
    todo: list[Variant] = []
    for v in spec.variants:
        done = _finished(vdir / v.name, v, opts.retry_failed) if opts.resume else None
        if done is not None:
            rows[v.name] = done
        else:
            todo.append(v)
    skipped = tuple(rows)
    cfg = None if spec.config_path is None else str(spec.config_path)
    if todo:
        client, cluster = _client(opts)
        try:
            futs = {client.submit(run_variant, v.name, v.overrides, cfg, str(vdir / v.name),
                                  opts.use_cache, opts.until, pure=False,
                                  key=f"inferctl-variant-{v.name}-{time.time_ns()}"): v
                    for v in todo}
            with CountProgress(f"sweep {spec.name}", total=len(spec.variants),
                               completed=len(skipped), enabled=opts.progress) as bar:
                for fut in as_completed(list(futs)):
                    v = futs[fut]
                    try:
                        row = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a lost worker fails one variant
                        row = {"name": v.name, "status": "error",
                               "error": f"{type(exc).__name__}: {exc}", "overrides": v.overrides}
                    rows[v.name] = row
                    if on_row is not None:
                        on_row(row)
                    bar.advance(f"variant {v.name}: {row.get('status')}")
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    ordered = tuple({**{k: v.values.get(k) for k in spec.swept_keys}, **rows[v.name]}
                    for v in spec.variants)
    csv_p, pq_p, html_p = write_summary(spec, ordered, out)
    return SweepResult(ordered, csv_p, pq_p, html_p, skipped, time.perf_counter() - t0)
