"""The main job: walk the stage graph (:data:`~inferctl.pipeline.graph.STAGES`), cached stage by stage.

Each stage's cache key is the hash of its version, the package's source digest, the
configuration sections it declares and the keys of the stages it needs, so a changed input
recomputes only its downstream stages.  ``inferctl run --stages`` prints the graph.
"""

from __future__ import annotations

import os
import platform
import secrets
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control

from inferctl._io import atomic_write_json, atomic_write_text
from inferctl._threads import blas_threads
from inferctl._version import __version__
from inferctl.design.loop_controller import InLoopController
from inferctl.errors import DataError
from inferctl.experiment.plan import load_recorded
from inferctl.experiment.protocol import Plant
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.graph import STAGES, check_graph, stages_until
from inferctl.pipeline.mimo_graph import graph_for
from inferctl.pipeline.mimo_plan import is_mimo_plan, load_recorded_mimo
from inferctl.pipeline.outputs import (
    commit_output,
    output_lock,
    prepare_output_dir,
    recover_output,
    remove_orphans,
    staging_dir,
    write_manifest,
)
from inferctl.pipeline.plan_kexp import planned_kexp
from inferctl.pipeline.progress import Reporter
from inferctl.pipeline.results_format import finalize_results
from inferctl.pipeline.stage import PlantSource, Stage, StageInputs, declared_config, stage_inputs
from inferctl.pipeline.store import DEFAULT_CACHE_MAX_MB, StageCache, prune_cache, source_digest
from inferctl.report.build import build_report
from inferctl.report.export import export_controllers
from inferctl.report.invariants import check_invariants

__all__ = ["RunInterrupted", "RunResult", "run_pipeline"]


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; ``stage`` names the stage that was running.

    Parameters
    ----------
    stage : str
        Label of the interrupted stage (``"startup"`` before the first one).

    Attributes
    ----------
    stage : str
        The same.
    """

    def __init__(self, stage: str) -> None:
        super().__init__(f"interrupted during {stage}; cached stages kept")
        self.stage = stage


def new_run_id() -> str:
    """Return a unique id of a run: UTC time, pid and 24 random bits.

    Returns
    -------
    str
        E.g. ``"20261215T134501Z-4242-a1b2c3"``.
    """
    return f"{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}-{os.getpid()}-{secrets.token_hex(3)}"


@dataclass(frozen=True)
class RunResult:
    """Where the run wrote its outputs, and which stages came from the cache.

    Attributes
    ----------
    report_path, results_path : Path
        ``report.html`` and ``results.json``.
    cache_hits, cache_misses : tuple of str
        Cached stages served from the cache and computed.
    timings_s : dict
        Seconds per stage label.
    stages : tuple of str
        The stages that ran, in order.
    run_id : str
        The id carried by ``results.json``, ``report.html`` and ``manifest.json``.
    """

    report_path: Path
    results_path: Path
    cache_hits: tuple[str, ...]
    cache_misses: tuple[str, ...]
    timings_s: dict[str, float]
    stages: tuple[str, ...] = ()
    run_id: str = ""


def _compute_stage(stage: Stage, cfg: RunConfig, outputs: Mapping[str, Any], keys: Mapping[str, str],
                   cache: StageCache, rep: Reporter,
                   source: PlantSource | None) -> tuple[Any, str]:
    """Run one stage (or fetch it from the cache); return ``(result, key)``."""
    key = cache.key(stage.name, stage.version, stage_inputs(stage, cfg, keys, source))
    label = stage.label_for(_has_truth(source))
    with rep.stage(label) as update:
        # compute sees only the declared sections: exactly what its key is made of
        inp = StageInputs(declared_config(stage, cfg), {n: outputs[n] for n in stage.needs},
                          update, source)
        if stage.cached:
            n_hits = len(cache.hits)
            result = cache.fetch(stage.name, key, lambda: stage.compute(inp))
            if len(cache.hits) > n_hits:
                rep.mark_cached(label)
        else:
            result = stage.compute(inp)
    return result, key


def _compute_all(stages: tuple[Stage, ...], cfg: RunConfig, cache: StageCache, rep: Reporter,
                 source: PlantSource | None) -> tuple[dict[str, Any], dict[str, str]]:
    """Run the stages in order; return their results and keys by name."""
    outputs: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for stage in stages:
        outputs[stage.name], keys[stage.name] = _compute_stage(stage, cfg, outputs, keys, cache,
                                                               rep, source)
    return outputs, keys


def _has_truth(source: PlantSource | None) -> bool:
    """Whether the run's plant has a truth (the twin built from ``[twin]`` has one)."""
    return source is None or source.plant.truth is not None


def _merge_section(results: dict[str, Any], part: Mapping[str, Any]) -> None:
    """Merge a stage's top-level sections into ``results`` (dicts merged one level deep)."""
    for name, value in part.items():
        if isinstance(value, dict) and isinstance(results.get(name), dict):
            results[name].update(value)
        else:
            results[name] = value


def _assemble_results(stages: tuple[Stage, ...], cfg: RunConfig, outputs: Mapping[str, Any],
                      keys: Mapping[str, str]) -> dict[str, Any]:
    """``results.json`` from the stages' results functions, plus the graph that produced it."""
    results: dict[str, Any] = {"config": cfg.data}
    for stage in stages:
        _merge_section(results, stage.results(cfg, outputs))
    results["stages"] = [{"name": s.name, "version": s.version, "thesis": s.thesis,
                          "needs": list(s.needs), "config": list(s.config), "key": keys[s.name],
                          "cached": s.cached} for s in stages]
    return results


def _run_info(cache: StageCache, rep: Reporter, run_id: str) -> dict[str, Any]:
    return {"run_id": run_id, "version": __version__, "python": platform.python_version(),
            "machine": platform.machine(), "cache_hits": list(cache.hits),
            "cache_misses": list(cache.misses), "timings_s": dict(rep.timings_s),
            "stage_sources": dict(rep.sources)}


def _exports(stages: tuple[Stage, ...], outputs: Mapping[str, Any]) -> dict[str, control.StateSpace]:
    out: dict[str, control.StateSpace] = {}
    for stage in stages:
        if stage.exports is not None:
            out.update(stage.exports(outputs[stage.name]))
    return out


def resolve_plant(cfg: RunConfig, plant: Plant | str | os.PathLike[str] | None = None,
                  kexp: InLoopController | None = None
                  ) -> tuple[Plant | None, InLoopController | None]:
    """Return the plant of a run and the ``K_exp`` given with it (issue 10).

    Parameters
    ----------
    cfg : RunConfig
        Its ``[plant]`` section names the plant when ``plant`` is ``None``: ``kind = "twin"``
        (``None`` is returned: the twin of the stage graph) or ``"recorded"`` with the plan
        folder ``data_dir``.
    plant : Plant or path, optional
        A plant (e.g. :func:`~inferctl.experiment.plan.load_recorded` of a plan), or a plan
        folder: its records are loaded and checked, and a ``K_exp`` the plan was made with is
        taken from it (:func:`~inferctl.pipeline.plan_kexp.planned_kexp`).
    kexp : ExperimentalController or LoopController, optional
        The ``K_exp`` that ran in the records' experiments, if given by the user.

    Returns
    -------
    tuple
        ``(plant or None for the twin, K_exp given or None)``.

    Raises
    ------
    DataError
        For records that fail their checks (naming the file), or a ``kexp`` without a plant
        other than the twin.
    """
    if plant is None:
        pl = cfg.data.get("plant", {})
        if pl.get("kind", "twin") == "recorded":
            plant = Path(pl["data_dir"])
    if isinstance(plant, (str, os.PathLike)) and is_mimo_plan(plant):  # issue 20
        return load_recorded_mimo(cfg, plant), kexp
    if isinstance(plant, (str, os.PathLike)):
        given = planned_kexp(plant)
        kexp = kexp if kexp is not None else given
        plant = load_recorded(plant)
    if plant is None and kexp is not None:
        raise DataError("kexp is the controller of recorded experiments: pass it with "
                        "plant=RecordedPlant (or a plan folder); the twin run tunes its own K_exp")
    return plant, kexp


def run_pipeline(cfg: RunConfig, out_dir: str | Path, *, use_cache: bool = True,
                 progress: bool = True, until: str | None = None,
                 cache_max_mb: float | None = DEFAULT_CACHE_MAX_MB,
                 plant: Plant | str | os.PathLike[str] | None = None,
                 kexp: InLoopController | None = None) -> RunResult:
    """Run the method (thesis Ch. 2-7) on the twin or recorded data; write ``report.html``, ``results.json``.

    The output folder is checked for writability and locked before any computing; the
    outputs are staged and committed as one unit (:mod:`inferctl.pipeline.outputs`), so the
    folder holds either the previous run's complete output or this one's.

    Parameters
    ----------
    cfg : RunConfig
        Configuration (``inferctl config`` prints the defaults).
    out_dir : str or Path
        Output folder; ``out_dir/cache`` holds the stage cache, ``out_dir/controllers`` the
        exported controllers, ``out_dir/manifest.json`` the run id and file digests.
    use_cache : bool
        Reuse cached stage results whose inputs are unchanged.
    progress : bool
        Report progress on stderr (bars on a terminal, timestamped lines otherwise).
    until : str, optional
        Name of the last stage to run (:data:`~inferctl.pipeline.graph.STAGES`); the results
        and the report then hold the stages up to it.
    cache_max_mb : float or None
        Size cap of ``out_dir/cache`` in MB: least recently used entries beyond it are removed
        after the run (never this run's); ``None`` for no cap.
    plant : Plant or path, optional
        Run the method on this plant instead of the twin: a
        :class:`~inferctl.experiment.RecordedPlant` (e.g. from
        :func:`~inferctl.experiment.plan.load_recorded`), a hardware driver, or a plan folder
        (records loaded and checked, a user's ``K_exp`` taken from its manifest).  Default: the
        ``[plant]`` section of ``cfg`` (:func:`resolve_plant`).  Every stage grades on the
        truth only when the plant has one (``plant.truth``); the truth-only stages
        (``Stage.truth_only``) do not run without it.
    kexp : ExperimentalController or LoopController, optional
        With a plant other than the twin: the ``K_exp`` its experiments ran with, used as it
        is (not re-tuned on the pilot record), or any other feedback controller in the loop
        (:class:`~inferctl.design.loop_controller.LoopController`, an iteration's step,
        :mod:`inferctl.pipeline.iterate`); a plan folder brings its own.

    Returns
    -------
    RunResult
        Paths of the outputs, cache hits, timings and the run id.

    Raises
    ------
    DataError
        For an unknown stage name in ``until``, or records that fail their checks.
    OutputError
        If the output folder is not a writable folder or another run holds its lock.
    RunInterrupted
        On Ctrl-C (a ``KeyboardInterrupt`` naming the stage); finished stages stay cached.

    Examples
    --------
    >>> import tempfile
    >>> from inferctl.pipeline.config import load_config
    >>> with tempfile.TemporaryDirectory() as out:
    ...     res = run_pipeline(load_config(), out, progress=False, until="plant")
    ...     res.stages, res.report_path.name
    (('plant',), 'report.html')
    """
    ext, given = resolve_plant(cfg, plant, kexp)
    source = None if ext is None else PlantSource(ext, given)
    has_truth = _has_truth(source)
    graph = graph_for(cfg)  # MIMO_STAGES when [plant] channels is not "siso" (issue 20)
    chosen = stages_until(until) if graph is STAGES else stages_until(until, graph)
    stages = tuple(st for st in chosen if has_truth or not st.truth_only)
    check_graph(stages)
    out = prepare_output_dir(Path(out_dir))
    rep = Reporter(enabled=progress)
    rep.current = "startup"
    try:
        with output_lock(out):
            recover_output(out)
            remove_orphans(out)
            rep.current = None
            # one BLAS thread unless the user's environment sets a count (inferctl._threads):
            # the small dense problems of the method run 10-30x slower with threaded OpenBLAS
            # on a busy machine, however the run is started
            with blas_threads(None):
                return _run_locked(stages, cfg, out, rep, source, use_cache=use_cache,
                                   cache_max_mb=cache_max_mb)
    except RunInterrupted:
        raise
    except KeyboardInterrupt as exc:
        raise RunInterrupted(rep.current or "writing the outputs") from exc


def _run_locked(stages: tuple[Stage, ...], cfg: RunConfig, out: Path, rep: Reporter,
                source: PlantSource | None, *, use_cache: bool,
                cache_max_mb: float | None) -> RunResult:
    """Run the stages and write the outputs, with the output folder locked and clean."""
    run_id = new_run_id()
    cache = StageCache(out / "cache", enabled=use_cache, code_digest=source_digest())
    t_start = time.perf_counter()
    with rep.session():
        outputs, keys = _compute_all(stages, cfg, cache, rep, source)
        results = _assemble_results(stages, cfg, outputs, keys)
        results["run"] = _run_info(cache, rep, run_id)
        results = finalize_results(results)
        results["invariants"] = [{"code": v.code, "message": v.message} for v in check_invariants(results)]
        with rep.stage("report"):
            html = build_report(results, [s.report for s in stages if s.report is not None])
    results["run"]["total_s"] = time.perf_counter() - t_start
    results["run"]["timings_s"] = dict(rep.timings_s)
    results["run"]["stage_sources"] = dict(rep.sources)
    staging = staging_dir(out, run_id)
    exported = export_controllers(_exports(stages, outputs), staging / "controllers", results=results)
    (staging / "controllers").mkdir(exist_ok=True)
    results["run"]["controllers_exported"] = [str(p.relative_to(staging)) for p in exported]
    atomic_write_json(staging / "results.json", results)
    atomic_write_text(staging / "report.html", html)
    write_manifest(staging, run_id, recommended=(results.get("summary") or {}).get("recommended"))
    commit_output(out, staging, run_id)
    if use_cache and cache_max_mb is not None:
        prune_cache(out / "cache", max_bytes=cache_max_mb * 1e6, keep=frozenset(keys.values()))
    return RunResult(out / "report.html", out / "results.json", tuple(cache.hits), tuple(cache.misses),
                     dict(rep.timings_s), tuple(s.name for s in stages), run_id)
