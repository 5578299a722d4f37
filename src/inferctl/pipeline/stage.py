"""The stage record of the pipeline's declarative graph (:mod:`inferctl.pipeline.graph`).

A :class:`Stage` says what a step of the method is called, which stages and configuration
sections it depends on, how it computes its frozen result from those inputs, what it adds to
``results.json``, which report section renders it and which controllers it exports.  The
runner (:mod:`inferctl.pipeline.run`) only walks the list; the cache key
(:func:`stage_inputs`), ``results.json``, the report, the CLI help and the README's stage
table are all derived from it.  See ``docs/ARCHITECTURE.md``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController
from inferctl.design.loop_controller import InLoopController, excitation_gain_of, two_dof_of
from inferctl.experiment.protocol import Plant, RecordedPlant
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import ConfigSection
from inferctl.pipeline.keys import ResultKey
from inferctl.pipeline.progress import ProgressCallback
from inferctl.report.document import Section

__all__ = ["Stage", "StageInputs"]

T = TypeVar("T")
S = TypeVar("S", bound=ConfigSection)


@dataclass(frozen=True, eq=False)
class PlantSource:
    """The plant a run is given instead of the twin built from ``[twin]`` (issue 10).

    Attributes
    ----------
    plant : Plant
        A :class:`~inferctl.experiment.RecordedPlant` (a plan's records) or a hardware driver;
        its ``truth`` says whether the stages can grade on a known truth.
    kexp : ExperimentalController, LoopController or None
        The ``K_exp`` the plan's experiments ran with when the user gave it (used as it is:
        no pilot, no re-tuning), or the controller of an iteration's previous step (issue 21);
        ``None``: tuned on the pilot record as on the twin.
    """

    plant: Plant
    kexp: InLoopController | None = None

    @property
    def digest(self) -> str:
        """Identity of the plant (and given ``K_exp``) for the cache keys (hex).

        A :class:`~inferctl.experiment.RecordedPlant` has the digest of its records; any other
        plant (hardware) gets a unique one, so its stages are never served from an old cache.
        """
        if isinstance(self.plant, RecordedPlant):
            h = hashlib.sha256(self.plant.digest.encode())
        else:
            h = hashlib.sha256(f"{type(self.plant).__qualname__}:{id(self.plant)}:"
                               f"{np.random.SeedSequence().entropy}".encode())
        if self.kexp is not None:
            K = self.kexp.K_discrete
            gain = self.kexp.k if isinstance(self.kexp, ExperimentalController) else np.nan
            h.update(b"".join(np.ascontiguousarray(np.asarray(m, dtype=float)).tobytes()
                              for m in (K.A, K.B, K.C, K.D, gain, self.kexp.ts_s)))
            eg = excitation_gain_of(self.kexp)
            if eg is not None:  # the excitation it ran with (issue 21)
                h.update(eg.freqs_hz.tobytes() + eg.gain.tobytes())
            K2 = two_dof_of(self.kexp)
            if K2 is not None:  # the criterion's [K1, K2] (issue 21)
                h.update(b"".join(np.ascontiguousarray(np.asarray(m, dtype=float)).tobytes()
                                  for m in (K2.A, K2.B, K2.C, K2.D)))
        return h.hexdigest()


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
    source : PlantSource or None
        The plant given to the run (read by the ``plant`` stage only); ``None``: the twin.
    """

    cfg: RunConfig
    up: Mapping[str, Any]
    progress: ProgressCallback
    source: PlantSource | None = None

    def get(self, key: ResultKey[T]) -> T:
        """Return the result of a stage this one needs, typed (``inp.get(keys.KEXP).kexp``).

        Parameters
        ----------
        key : ResultKey
            The stage's key (:mod:`inferctl.pipeline.keys`).

        Returns
        -------
        object
            Its frozen result.
        """
        return key.of(self.up)

    def section(self, cls: type[S]) -> S:
        """Return a configuration section this stage declares, typed (``inp.section(StepSection)``).

        Parameters
        ----------
        cls : type
            A :mod:`~inferctl.pipeline.config_sections` class.

        Returns
        -------
        ConfigSection
            The section, built from the stage's declared configuration (``KeyError`` naming
            the stage for a section outside ``Stage.config``, hence outside its cache key).
        """
        return cls.of(self.cfg)


#: ``compute(inputs) -> frozen result``.
Compute = Callable[[StageInputs], Any]
#: ``results(cfg, outputs) -> {top-level results.json key: dict}``; ``outputs`` holds the
#: results of this stage and of every stage before it in the graph.
ResultsSection = Callable[[RunConfig, Mapping[str, Any]], dict[str, Any]]
#: ``render(results) -> Section``: reads only the ``results.json`` dict (numpy arrays intact).
ReportSection = Callable[[Mapping[str, Any]], Section]
#: ``controllers(result) -> {file stem: discrete controller}`` to export to ``OUT/controllers``.
Exports = Callable[[Any], dict[str, control.StateSpace]]


def report_by_truth(with_truth: ReportSection, without_truth: ReportSection,
                    has_truth: Callable[[Mapping[str, Any]], bool]) -> ReportSection:
    """Return a renderer that picks a stage's section variant from what its results hold.

    Parameters
    ----------
    with_truth, without_truth : callable
        The section renderers of a run on a plant with a truth and without one.
    has_truth : callable
        ``has_truth(results)``: whether the stage wrote its variant with the truth.

    Returns
    -------
    callable
        ``render(results) -> Section``.
    """
    def render(r: Mapping[str, Any]) -> Section:
        return with_truth(r) if has_truth(r) else without_truth(r)
    return render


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
    truth_only : bool
        The stage is graded on the truth only (it has no model-based part): it runs only on
        a plant with a truth (``Plant.truth``).
    label_without_truth : str, optional
        The label on a plant without truth (default: ``label``).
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
    truth_only: bool = False
    label_without_truth: str | None = None

    def label_for(self, has_truth: bool) -> str:
        """Return the label on a plant with or without truth.

        Parameters
        ----------
        has_truth : bool
            Whether the run's plant has a truth.

        Returns
        -------
        str
            ``label``, or ``label_without_truth`` when given and there is no truth.
        """
        return self.label if has_truth or self.label_without_truth is None else self.label_without_truth


class _DeclaredSections(dict[str, Any]):
    """The configuration sections a stage declares; reading another one raises (issue 19)."""

    def __init__(self, data: Mapping[str, Any], stage: str, sections: tuple[str, ...]) -> None:
        super().__init__({k: data[k] for k in sections})
        self.stage = stage

    def __missing__(self, key: str) -> Any:
        raise KeyError(f"stage {self.stage!r} reads the configuration key {key!r} but does not "
                       "declare it in Stage.config, so its cache key would not change with it; "
                       "add it to the stage's config")


def declared_config(stage: Stage, cfg: RunConfig) -> RunConfig:
    """Return the configuration as the stage sees it: only the sections it declares.

    A stage's ``compute`` receives this view, and its cache key (:func:`stage_inputs`) is made
    of exactly these sections, so the key covers everything the computation can read.

    Parameters
    ----------
    stage : Stage
        The stage (its ``config``).
    cfg : RunConfig
        The run's configuration.

    Returns
    -------
    RunConfig
        The view; ``data[key]`` and ``section(key)`` raise ``KeyError`` for an undeclared key.
    """
    return RunConfig(_DeclaredSections(cfg.data, stage.name, stage.config), cfg.warnings)


def stage_inputs(stage: Stage, cfg: RunConfig, keys: Mapping[str, str],
                 source: PlantSource | None = None) -> dict[str, Any]:
    """Everything that determines a stage's result, for its cache key.

    Parameters
    ----------
    stage : Stage
        The stage.
    cfg : RunConfig
        The configuration.
    keys : mapping
        Keys of the stages computed so far (must contain ``stage.needs``).
    source : PlantSource, optional
        The plant given to the run: its digest enters the keys of the stages that need no
        other (the ``plant`` stage), and through them every key downstream.

    Returns
    -------
    dict
        ``{"config": {section: value}, "up": {stage: key}}`` (and ``"plant"``: the given
        plant's digest); the cache adds the stage's version and the code digest.
    """
    out: dict[str, Any] = {"config": dict(declared_config(stage, cfg).data),
                           "up": {n: keys[n] for n in stage.needs}}
    if source is not None and not stage.needs:
        out["plant"] = source.digest
    return out
