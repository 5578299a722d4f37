"""Typed references to the results of the MIMO stages (:data:`~inferctl.pipeline.mimo_graph.MIMO_STAGES`).

As :mod:`inferctl.pipeline.keys` for the SISO graph: ``inp.get(mimo_keys.MIMO_PLANT)`` is a
:class:`~inferctl.pipeline.stage_mimo_plant.MimoPlantStage`.  One key per MIMO stage, named like it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from inferctl.pipeline.keys import ResultKey

if TYPE_CHECKING:
    from inferctl.pipeline.stage_mimo_comparison import MimoComparisonStage
    from inferctl.pipeline.stage_mimo_experiment import MimoExperimentStage
    from inferctl.pipeline.stage_mimo_identification import MimoIdentificationStage
    from inferctl.pipeline.stage_mimo_nominal import MimoNominalStage
    from inferctl.pipeline.stage_mimo_plant import MimoPlantStage
    from inferctl.pipeline.stage_mimo_robust import MimoRobustStage, MimoTruthStage
    from inferctl.pipeline.stage_mimo_validation import MimoValidationStage

__all__ = ["MIMO_COMPARISON", "MIMO_EXPERIMENT", "MIMO_IDENTIFICATION", "MIMO_NOMINAL",
           "MIMO_PLANT", "MIMO_ROBUST", "MIMO_TRUTH", "MIMO_VALIDATION"]

MIMO_PLANT: ResultKey[MimoPlantStage] = ResultKey("mimo_plant")
MIMO_EXPERIMENT: ResultKey[MimoExperimentStage] = ResultKey("mimo_experiment")
MIMO_IDENTIFICATION: ResultKey[MimoIdentificationStage] = ResultKey("mimo_identification")
MIMO_NOMINAL: ResultKey[MimoNominalStage] = ResultKey("mimo_nominal")
MIMO_VALIDATION: ResultKey[MimoValidationStage] = ResultKey("mimo_validation")
MIMO_ROBUST: ResultKey[MimoRobustStage] = ResultKey("mimo_robust")
MIMO_TRUTH: ResultKey[MimoTruthStage] = ResultKey("mimo_truth")
MIMO_COMPARISON: ResultKey[MimoComparisonStage] = ResultKey("mimo_comparison")
