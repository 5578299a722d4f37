"""inferctl.design: weights, K_exp, margins, the four/nine-block problems and H-infinity synthesis.

Thesis Ch. 3 (the inferential problem), Sec. 4.5 (weights, ``K_exp``) and Ch. 5 (nominal
designs).  Every function works on the user's own models or frequency-response data:

- :func:`design_kexp`: the experimental controller of eq. (4.19) for a chosen crossover.
- :func:`margins_from_frd`, :func:`margins_from_model`: gain, phase and modulus margins
  (Table 4.1).
- :func:`four_block_plant`, :func:`nine_block_plant`: the H-infinity problems (eq. 3.4, 3.12);
  :func:`design_nominal` synthesizes both (Ch. 5).

The functions :func:`inferctl.design.hinfsyn.hinfsyn` and :func:`inferctl.design.margins.margins`
are not re-exported here: their names are those of their modules (``inferctl.design.hinfsyn``
must stay the module); the package top level has them (``inferctl.hinfsyn``, ``inferctl.margins``).
- :func:`J4`, :func:`J9`, :func:`criteria_on_frd`, :func:`refined_criterion`: the criteria
  (eq. 3.5, 3.14) on models or data.
- :func:`mimo_weights_for_plant`, :func:`mimo_four_block_plant`, :func:`mimo_nine_block_plant`,
  :func:`design_nominal_mimo`, :func:`mimo_J4`, :func:`mimo_J9`: the same for ``m`` inputs,
  ``p`` measurements and ``q`` performance variables (static decoupling, docs/mimo.md).
- :func:`dc_prefilter`, :func:`best_achievable`: the static reference prefilter and the best
  nine-block design on a plant's exact model.
"""

from inferctl.design.best import BestAchievable, best_achievable
from inferctl.design.criteria import J4, J9, closed_loop_rz
from inferctl.design.evaluate import (
    ClosedLoopResponses,
    StepRun,
    closed_loop_responses,
    criteria_on_frd,
    refined_criterion,
    rms_step_difference,
    stable_on_twin,
    step_on_twin,
    to_sampling_time,
)
from inferctl.design.hinfsyn import GammaFeasibility, HinfSynthesisResult, hinfsyn_gamma
from inferctl.design.kexp import KEXP_PARAMS, ExperimentalController, design_kexp, gy_magnitude_at
from inferctl.design.margins import Margins, loop_frd, margins_from_frd, margins_from_model
from inferctl.design.mimo_nominal import (
    MimoCriteria,
    MimoNominalDesign,
    design_nominal_mimo,
    mimo_J4,
    mimo_J9,
    reference_map,
)
from inferctl.design.mimo_problems import (
    mimo_final_controller,
    mimo_four_block_plant,
    mimo_nine_block_plant,
    shaped_four_block_plant,
)
from inferctl.design.mimo_weights import (
    MimoWeights,
    StaticDecoupling,
    mimo_weights_for_plant,
    static_decoupling,
)
from inferctl.design.nominal import (
    NominalDesign,
    StepMetrics,
    StepResponse,
    design_nominal,
    step_responses,
)
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.design.problems import (
    final_controller,
    four_block_plant,
    inferential_loop,
    nine_block_plant,
    shaped_controller,
)
from inferctl.design.weights import LeadLagIntegrator, Weights, default_w1, discretize, tr_filter

__all__ = [
    "J4",
    "J9",
    "KEXP_PARAMS",
    "BestAchievable",
    "ClosedLoopResponses",
    "ExperimentalController",
    "GammaFeasibility",
    "HinfSynthesisResult",
    "LeadLagIntegrator",
    "Margins",
    "MimoCriteria",
    "MimoNominalDesign",
    "MimoWeights",
    "NominalDesign",
    "StaticDecoupling",
    "StepMetrics",
    "StepResponse",
    "StepRun",
    "Weights",
    "best_achievable",
    "closed_loop_responses",
    "closed_loop_rz",
    "criteria_on_frd",
    "dc_prefilter",
    "default_w1",
    "design_kexp",
    "design_nominal",
    "design_nominal_mimo",
    "discretize",
    "final_controller",
    "four_block_plant",
    "gy_magnitude_at",
    "hinfsyn_gamma",
    "inferential_loop",
    "loop_frd",
    "margins_from_frd",
    "margins_from_model",
    "mimo_J4",
    "mimo_J9",
    "mimo_final_controller",
    "mimo_four_block_plant",
    "mimo_nine_block_plant",
    "mimo_weights_for_plant",
    "nine_block_plant",
    "reference_map",
    "refined_criterion",
    "rms_step_difference",
    "scale_reference",
    "shaped_controller",
    "shaped_four_block_plant",
    "stable_on_twin",
    "static_decoupling",
    "step_on_twin",
    "step_responses",
    "to_sampling_time",
    "tr_filter",
]
