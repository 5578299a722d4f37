"""Robust inferential control (thesis Ch. 7): structured singular value, skewed mu, D-K iteration.

- :mod:`~inferctl.robust.blocks`: block structures (eq. 3.9, 7.2), fixed (uncertainty) marks.
- :mod:`~inferctl.robust.mu_upper`, :mod:`~inferctl.robust.mu_lower`, :mod:`~inferctl.robust.mu`:
  D-scaled upper bound (method of centers, :mod:`~inferctl.robust.centers`), power-iteration
  lower bound, both with the gap per frequency.
- :mod:`~inferctl.robust.skewed`: skewed mu (Def. 7.1, eq. 7.5).
- :mod:`~inferctl.robust.dscale_fit`, :mod:`~inferctl.robust.dk`: D-scale fits and D-K iteration
  (eq. 7.4, 7.6).
- :mod:`~inferctl.robust.worst_case`: ``J_WC`` (Table 7.1).
- :mod:`~inferctl.robust.reduce`: controller reduction (coprime balanced truncation).
- :mod:`~inferctl.robust.plants`, :mod:`~inferctl.robust.design`: robust four-/nine-block plants
  from the validated model set and :func:`design_robust`.
- :mod:`~inferctl.robust.refine`: the set's plants with their structures, ``J_WC`` refined near
  its peaks; :mod:`~inferctl.robust.balance`: well-conditioned realizations of D-K controllers.
- :mod:`~inferctl.robust.mimo_gamma`, :mod:`~inferctl.robust.mimo_analysis`: the consistent
  gamma of a full MIMO block as a skewed mu, and ``J_WC`` of MIMO controllers on the full-block
  model set (issue 20 item 5, ``docs/mimo.md``); :mod:`~inferctl.robust.mimo_plants`,
  :mod:`~inferctl.robust.mimo_design`: that set in state space and ``K9_RP``/``K4_RP`` by
  skewed-mu D-K with full-block D-scales; :mod:`~inferctl.robust.mimo_compare` (with
  ``mimo_compare_types``, ``mimo_compare_chain``, ``mimo_compare_modes``): what an extra actuator
  buys, measured on the twin's truth (issue 20 item 6).

Derivations: ``docs/robust.md``.
"""

from inferctl.robust.balance import balanced_realization
from inferctl.robust.blocks import Block, BlockStructure, full_block, repeated_scalar
from inferctl.robust.centers import CentersOptions
from inferctl.robust.design import RobustDesign, RobustOptions, design_robust
from inferctl.robust.dk import DKInfo, DKIteration, DKOptions, DKResult, dk_iteration
from inferctl.robust.dscale_fit import DScaleFit, fit_dscale
from inferctl.robust.mimo_analysis import MimoRobustResponse, mimo_robust_response, mimo_worst_case
from inferctl.robust.mimo_compare import compare_configurations
from inferctl.robust.mimo_compare_modes import ModalParticipation, modal_participation
from inferctl.robust.mimo_compare_types import (
    ActuatorComparison,
    CompareOptions,
    CompareSpec,
    ConfigurationResult,
    DesignFigures,
    comparison_markdown,
)
from inferctl.robust.mimo_design import MimoRobustDesign, MimoRobustOptions, design_robust_mimo
from inferctl.robust.mimo_gamma import MimoGammaResult, mimo_consistent_gamma
from inferctl.robust.mimo_plants import MimoRobustPlants, mimo_robust_plants
from inferctl.robust.mu import MuBounds, mu_bounds
from inferctl.robust.mu_lower import MuLowerBound, mu_lower_bound
from inferctl.robust.mu_upper import MuUpperBound, mu_upper_bound
from inferctl.robust.plants import robust_four_block_plant, robust_nine_block_plant
from inferctl.robust.reduce import ReductionResult, coprime_balanced_truncation, reduce_controller
from inferctl.robust.refine import refine_worst_case, robust_set_plants
from inferctl.robust.skewed import SkewedMu, skewed_mu
from inferctl.robust.worst_case import WorstCase, worst_case_of_response, worst_case_performance

__all__ = [
    "ActuatorComparison",
    "Block",
    "BlockStructure",
    "CentersOptions",
    "CompareOptions",
    "CompareSpec",
    "ConfigurationResult",
    "DKInfo",
    "DKIteration",
    "DKOptions",
    "DKResult",
    "DScaleFit",
    "DesignFigures",
    "MimoGammaResult",
    "MimoRobustDesign",
    "MimoRobustOptions",
    "MimoRobustPlants",
    "MimoRobustResponse",
    "ModalParticipation",
    "MuBounds",
    "MuLowerBound",
    "MuUpperBound",
    "ReductionResult",
    "RobustDesign",
    "RobustOptions",
    "SkewedMu",
    "WorstCase",
    "balanced_realization",
    "compare_configurations",
    "comparison_markdown",
    "coprime_balanced_truncation",
    "design_robust",
    "design_robust_mimo",
    "dk_iteration",
    "fit_dscale",
    "full_block",
    "mimo_consistent_gamma",
    "mimo_robust_plants",
    "mimo_robust_response",
    "mimo_worst_case",
    "modal_participation",
    "mu_bounds",
    "mu_lower_bound",
    "mu_upper_bound",
    "reduce_controller",
    "refine_worst_case",
    "repeated_scalar",
    "robust_four_block_plant",
    "robust_nine_block_plant",
    "robust_set_plants",
    "skewed_mu",
    "worst_case_of_response",
    "worst_case_performance",
]
