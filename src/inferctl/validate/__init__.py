"""Model validation for robust control (thesis Ch. 6, App. B).

- :mod:`~inferctl.validate.youla`: the dual-Youla model set (Def. 6.1, Thm 6.1, eq. 6.25)
  on a grid, its inverse map (6.15) and the Bezout check.
- :mod:`~inferctl.validate.interconnect`: the model set in state space: the upper LFT for
  synthesis and the weighted interconnection ``M_hat`` (6.26).
- :mod:`~inferctl.validate.disturbance`: validation data sets and the deterministic disturbance
  model (Def. 6.2, eq. 6.29-6.34).
- :mod:`~inferctl.validate.perturbation`, :mod:`~inferctl.validate.discs`: smallest and
  consistent ``|Delta|`` per frequency, exactly (disc geometry).
- :mod:`~inferctl.validate.ssv`: generalized structured singular value (Def. 6.3, Prop. 6.1)
  and the bisection for the smallest ``gamma``.
- :mod:`~inferctl.validate.overbound`: automatic parametric overbounds (Sec. 6.3, 8.2).
- :mod:`~inferctl.validate.bands`: model-set bands (App. B, Fig. 6.10-6.12).
- :mod:`~inferctl.validate.truth`: the twin's true perturbation against the set.
- :mod:`~inferctl.validate.mimo_youla`, :mod:`~inferctl.validate.mimo_consistent`: the MIMO
  dual-Youla set with full (non-square) blocks and its consistent ellipsoids (issue 20 item 5;
  the consistent gamma as a skewed mu is :func:`inferctl.robust.mimo_consistent_gamma`).
- :mod:`~inferctl.validate.api`: :func:`validate_model`, the one entry point;
  :func:`validation_to_json` gives the ``validation`` section of ``results.json``.
"""

from inferctl.validate.api import datasets_from_experiments, validate_identified, validate_model
from inferctl.validate.bands import ModelSetBands, model_set_bands
from inferctl.validate.disturbance import (
    DisturbanceModel,
    ValidationData,
    disturbance_model,
    validation_data,
    validation_data_from_record,
)
from inferctl.validate.interconnect import (
    plant_from_delta_ss,
    uncertain_plant,
    uncertain_plant_weighted,
    weighted_interconnection,
)
from inferctl.validate.mimo_consistent import (
    MimoBlockProblem,
    MimoEllipsoid,
    MimoValidationData,
    column_scaling,
    ellipsoid_radius,
    mimo_block_problem,
    mimo_ellipsoid,
    mimo_validation_data,
)
from inferctl.validate.mimo_youla import (
    MimoDeltas,
    MimoYoulaGrid,
    mimo_closed_loop_column,
    mimo_delta_from_plant,
    mimo_plant_from_delta,
    mimo_youla_grid,
)
from inferctl.validate.overbound import Overbound, OverboundOptions, fit_overbound
from inferctl.validate.perturbation import GammaResult, block_problem, exact_gamma
from inferctl.validate.result import ValidationOptions, ValidationResult, validation_to_json
from inferctl.validate.ssv import GssvBlock, bisection_gamma, gssv
from inferctl.validate.truth import true_deltas
from inferctl.validate.youla import (
    DeltaPair,
    DualYoula,
    Shaping,
    YoulaGrid,
    closed_loop_column,
    delta_from_plant,
    dual_youla,
    dual_youla_identified,
    plant_from_delta,
    youla_grid,
)

__all__ = [
    "DeltaPair",
    "DisturbanceModel",
    "DualYoula",
    "GammaResult",
    "GssvBlock",
    "MimoBlockProblem",
    "MimoDeltas",
    "MimoEllipsoid",
    "MimoValidationData",
    "MimoYoulaGrid",
    "ModelSetBands",
    "Overbound",
    "OverboundOptions",
    "Shaping",
    "ValidationData",
    "ValidationOptions",
    "ValidationResult",
    "YoulaGrid",
    "bisection_gamma",
    "block_problem",
    "closed_loop_column",
    "column_scaling",
    "datasets_from_experiments",
    "delta_from_plant",
    "disturbance_model",
    "dual_youla",
    "dual_youla_identified",
    "ellipsoid_radius",
    "exact_gamma",
    "fit_overbound",
    "gssv",
    "mimo_block_problem",
    "mimo_closed_loop_column",
    "mimo_delta_from_plant",
    "mimo_ellipsoid",
    "mimo_plant_from_delta",
    "mimo_validation_data",
    "mimo_youla_grid",
    "model_set_bands",
    "plant_from_delta",
    "plant_from_delta_ss",
    "true_deltas",
    "uncertain_plant",
    "uncertain_plant_weighted",
    "validate_identified",
    "validate_model",
    "validation_data",
    "validation_data_from_record",
    "validation_to_json",
    "weighted_interconnection",
    "youla_grid",
]
