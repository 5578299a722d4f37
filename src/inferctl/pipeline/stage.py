"""The stage record of the pipeline's declarative graph (:mod:`inferctl.pipeline.graph`).

A :class:`Stage` says what a step of the method is called, which stages and configuration
sections it depends on, how it computes its frozen result from those inputs, what it adds to
``results.json``, which report section renders it and which controllers it exports.  The
runner (:mod:`inferctl.pipeline.run`) only walks the list; the cache key
(:func:`stage_inputs`), ``results.json``, the report, the CLI help and the README's stage
table are all derived from it.  See ``docs/ARCHITECTURE.md``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import control

from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.progress import ProgressCallback
from inferctl.report.document import Section

__all__ = ["Stage", "StageInputs"]


@dataclass(frozen=True)
class StageInputs:
    """What a stage's ``compute`` receives.

    Attributes
    ----------
    cfg : RunConfig
        The run's configuration (a stage reads only the sections it declares).
    up : Mapping
        ``{stage name: frozen result}`` of the stages it depends on (``Stage.needs``).
    progress : callable
        ``progress(done, total)`` advancing the stage's progress bar.
    """

    cfg: RunConfig
    up: Mapping[str, Any]
    progress: ProgressCallback


#: ``compute(inputs) -> frozen result``.
Compute = Callable[[StageInputs], Any]
#: ``results(cfg, outputs) -> {top-level results.json key: dict}``; ``outputs`` holds the
#: results of this stage and of every stage before it in the graph.
ResultsSection = Callable[[RunConfig, Mapping[str, Any]], dict[str, Any]]
#: ``render(results) -> Section``: reads only the ``results.json`` dict (numpy arrays intact).
ReportSection = Callable[[Mapping[str, Any]], Section]
#: ``controllers(result) -> {file stem: discrete controller}`` to export to ``OUT/controllers``.
Exports = Callable[[Any], dict[str, control.StateSpace]]


@dataclass(frozen=True)
class Stage:
    """One step of the method in the pipeline's graph.

    Parameters
    ----------
    name : str
        Identifier (``--until NAME``, cache file names, ``results["stages"]``).
    version : str
        Code version; bump it when the stage's algorithm changes (old cache entries are then
        ignored; any source change also invalidates them through the code digest).
    label : str
        Human label (progress bars, timings).
    thesis : str
        Thesis reference, e.g. ``"Sec. 4.5.2, eq. (4.19)"``.
    what : str
        One sentence for the README's stage table and the CLI help.
    needs : tuple of str
        Stages whose results ``compute`` reads; their keys enter this stage's key.
    config : tuple of str
        Top-level configuration keys (sections such as ``"weights"`` or scalars such as
        ``"seed"``) that enter the key.
    compute : callable
        ``compute(StageInputs) -> frozen result``.
    results : callable
        ``results(cfg, outputs) -> dict`` of top-level ``results.json`` keys (merged one
        level deep, so two stages may fill the same section).
    report : callable, optional
        Renderer of the stage's report section, ``render(results) -> Section``.
    cached : bool
        Keep the result in the on-disk cache (False for cheap stages).
    exports : callable, optional
        Discrete controllers to write to ``OUT/controllers``.
    """

    name: str
    version: str
    label: str
    thesis: str
    what: str
    needs: tuple[str, ...]
    config: tuple[str, ...]
    compute: Compute
    results: ResultsSection
    report: ReportSection | None = None
    cached: bool = True
    exports: Exports | None = None


def stage_inputs(stage: Stage, cfg: RunConfig, keys: Mapping[str, str]) -> dict[str, Any]:
    """Everything that determines a stage's result, for its cache key.

    Parameters
    ----------
    stage : Stage
        The stage.
    cfg : RunConfig
        The configuration.
    keys : mapping
        Keys of the stages computed so far (must contain ``stage.needs``).

    Returns
    -------
    dict
        ``{"config": {section: value}, "up": {stage: key}}``; the cache adds the stage's
        version and the code digest.
    """
    return {"config": {c: cfg.data[c] for c in stage.config},
            "up": {n: keys[n] for n in stage.needs}}
