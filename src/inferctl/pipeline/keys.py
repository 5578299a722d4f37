"""Typed references to the stage results: ``inp.get(keys.KEXP)`` is a :class:`KexpStage`.

A stage reads the results of the stages it needs through these keys
(:meth:`~inferctl.pipeline.stage.StageInputs.get`) and its ``results`` function reads the
outputs of the stages before it with :meth:`ResultKey.of`; the type checker then knows what
each one is, and a test (``tests/pipeline/test_contracts.py``) keeps string subscripts of
``inp.up`` out of the pipeline.  One key per stage of :data:`~inferctl.pipeline.graph.STAGES`,
named like it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic, TypeVar, cast

if TYPE_CHECKING:
    from inferctl.design.best import BestAchievable
    from inferctl.design.weights import Weights
    from inferctl.identify.control_relevant import ControlRelevantIdentification
    from inferctl.pipeline.control_stages import ControllerStage
    from inferctl.pipeline.kexp_steps import KexpStage
    from inferctl.pipeline.stage_bla import DetectionStage
    from inferctl.pipeline.stage_checks import RunWarning
    from inferctl.pipeline.stage_kexp import KexpMargins
    from inferctl.pipeline.stage_plant import PlantStage
    from inferctl.pipeline.stage_robust import RobustStage
    from inferctl.pipeline.stage_validation import ValidationStage
    from inferctl.pipeline.stages import IdentificationExperiment

__all__ = ["BEST_ACHIEVABLE", "BLA", "CHECKS", "EXPERIMENT", "FEM_DESIGN", "IDENTIFICATION", "KEXP",
           "KEXP_MARGINS", "NOMINAL", "PLANT", "ROBUST", "VALIDATION", "WEIGHTS", "ResultKey"]

T = TypeVar("T")


@dataclass(frozen=True)
class ResultKey(Generic[T]):
    """The result of one stage, by the stage's name, with its type.

    Attributes
    ----------
    name : str
        The stage's name (``Stage.name``).
    """

    name: str

    def of(self, results: Mapping[str, Any]) -> T:
        """Return this stage's result from ``{stage name: result}``.

        Parameters
        ----------
        results : Mapping
            Stage results (``StageInputs.up``, or the outputs given to ``results``).

        Returns
        -------
        object
            The result, typed.

        Raises
        ------
        KeyError
            When the stage is not among ``results`` (not in the stage's ``needs``, or not run).
        """
        if self.name not in results:
            raise KeyError(f"stage {self.name!r} is not among the inputs ({', '.join(results)}); "
                           "add it to the stage's needs")
        return cast(T, results[self.name])


PLANT: ResultKey[PlantStage] = ResultKey("plant")
KEXP: ResultKey[KexpStage] = ResultKey("kexp")
BLA: ResultKey[DetectionStage] = ResultKey("bla")
EXPERIMENT: ResultKey[IdentificationExperiment] = ResultKey("experiment")
KEXP_MARGINS: ResultKey[KexpMargins] = ResultKey("kexp_margins")
WEIGHTS: ResultKey[Weights] = ResultKey("weights")
FEM_DESIGN: ResultKey[ControllerStage] = ResultKey("fem_design")
IDENTIFICATION: ResultKey[ControlRelevantIdentification] = ResultKey("identification")
BEST_ACHIEVABLE: ResultKey[BestAchievable] = ResultKey("best_achievable")
NOMINAL: ResultKey[ControllerStage] = ResultKey("nominal")
CHECKS: ResultKey[tuple[RunWarning, ...]] = ResultKey("checks")
VALIDATION: ResultKey[ValidationStage] = ResultKey("validation")
ROBUST: ResultKey[RobustStage] = ResultKey("robust")
