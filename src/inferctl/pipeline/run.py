"""The main job: walk the stage graph (:data:`~inferctl.pipeline.graph.STAGES`), cached stage by stage.

Each stage's cache key is the hash of its version, the package's source digest, the
configuration sections it declares and the keys of the stages it needs, so a changed input
recomputes only its downstream stages.  ``inferctl run --stages`` prints the graph.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control

from inferctl._io import atomic_write_json, atomic_write_text
from inferctl._version import __version__
from inferctl.experiment.protocol import Plant
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.graph import check_graph, stages_until
from inferctl.pipeline.progress import Reporter
from inferctl.pipeline.stage import Stage, StageInputs, stage_inputs
from inferctl.pipeline.stage_recorded import external_plant_graph
from inferctl.pipeline.store import StageCache, source_digest
from inferctl.report.build import build_report
from inferctl.report.export import export_controllers

__all__ = ["RunResult", "run_pipeline"]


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
    """

    report_path: Path
    results_path: Path
    cache_hits: tuple[str, ...]
    cache_misses: tuple[str, ...]
    timings_s: dict[str, float]
    stages: tuple[str, ...] = ()


def _compute_stage(stage: Stage, cfg: RunConfig, outputs: Mapping[str, Any], keys: Mapping[str, str],
                   cache: StageCache, rep: Reporter) -> tuple[Any, str]:
    """Run one stage (or fetch it from the cache); return ``(result, key)``."""
    key = cache.key(stage.name, stage.version, stage_inputs(stage, cfg, keys))
    with rep.stage(stage.label) as update:
        inp = StageInputs(cfg, {n: outputs[n] for n in stage.needs}, update)
        result = cache.fetch(stage.name, key, lambda: stage.compute(inp)) if stage.cached \
            else stage.compute(inp)
    return result, key


def _compute_all(stages: tuple[Stage, ...], cfg: RunConfig, cache: StageCache,
                 rep: Reporter) -> tuple[dict[str, Any], dict[str, str]]:
    """Run the stages in order; return their results and keys by name."""
    outputs: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for stage in stages:
        outputs[stage.name], keys[stage.name] = _compute_stage(stage, cfg, outputs, keys, cache, rep)
    return outputs, keys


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


def _run_info(cache: StageCache, rep: Reporter) -> dict[str, Any]:
    return {"version": __version__, "python": platform.python_version(),
            "machine": platform.machine(), "cache_hits": list(cache.hits),
            "cache_misses": list(cache.misses), "timings_s": dict(rep.timings_s)}


def _exports(stages: tuple[Stage, ...], outputs: Mapping[str, Any]) -> dict[str, control.StateSpace]:
    out: dict[str, control.StateSpace] = {}
    for stage in stages:
        if stage.exports is not None:
            out.update(stage.exports(outputs[stage.name]))
    return out


def run_pipeline(cfg: RunConfig, out_dir: str | Path, *, use_cache: bool = True,
                 progress: bool = True, until: str | None = None,
                 plant: Plant | None = None) -> RunResult:
    """Run the method (thesis Ch. 2-5) on the digital twin; write ``report.html`` and ``results.json``.

    Parameters
    ----------
    cfg : RunConfig
        Configuration (``inferctl config`` prints the defaults).
    out_dir : str or Path
        Output folder; ``out_dir/cache`` holds the stage cache, ``out_dir/controllers`` the
        exported controllers.
    use_cache : bool
        Reuse cached stage results whose inputs are unchanged.
    progress : bool
        Draw progress bars on stderr.
    until : str, optional
        Name of the last stage to run (:data:`~inferctl.pipeline.graph.STAGES`); the results
        and the report then hold the stages up to it.
    plant : Plant, optional
        Run the method on this plant instead of the twin: a
        :class:`~inferctl.experiment.RecordedPlant` (e.g. from
        :func:`~inferctl.experiment.plan.load_recorded`) or a hardware driver.  Stages that
        need the twin's truth are left out (:func:`~inferctl.pipeline.stage_recorded.external_plant_graph`).

    Returns
    -------
    RunResult
        Paths of the outputs, cache hits and timings.

    Raises
    ------
    DataError
        For an unknown stage name in ``until``.

    Examples
    --------
    >>> import tempfile
    >>> from inferctl.pipeline.config import load_config
    >>> with tempfile.TemporaryDirectory() as out:
    ...     res = run_pipeline(load_config(), out, progress=False, until="plant")
    ...     res.stages, res.report_path.name
    (('plant',), 'report.html')
    """
    stages = stages_until(until)
    if plant is not None:
        stages = external_plant_graph(stages, plant)
    check_graph(stages)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache = StageCache(out / "cache", enabled=use_cache, code_digest=source_digest())
    rep = Reporter(enabled=progress)
    t_start = time.perf_counter()
    with rep.session():
        outputs, keys = _compute_all(stages, cfg, cache, rep)
        results = _assemble_results(stages, cfg, outputs, keys)
        results["run"] = _run_info(cache, rep)
        with rep.stage("report"):
            html = build_report(results, [s.report for s in stages if s.report is not None])
    results["run"]["total_s"] = time.perf_counter() - t_start
    results["run"]["timings_s"] = dict(rep.timings_s)
    exported = export_controllers(_exports(stages, outputs), out / "controllers")
    results["run"]["controllers_exported"] = [str(p.relative_to(out)) for p in exported]
    results_path = atomic_write_json(out / "results.json", results)
    report_path = atomic_write_text(out / "report.html", html)
    return RunResult(report_path, results_path, tuple(cache.hits), tuple(cache.misses),
                     dict(rep.timings_s), tuple(s.name for s in stages))
