"""Model validation for robust control (thesis Ch. 6, App. B).

- :mod:`~inferctl.validate.dual_youla`: the dual-Youla model set (Def. 6.1, Thm 6.1, eq. 6.25)
  on a grid, its inverse map (6.15) and the Bezout check.
- :mod:`~inferctl.validate.interconnect`: the model set in state space: the upper LFT for
  synthesis and the weighted interconnection ``M_hat`` (6.26).
"""

from inferctl.validate.dual_youla import (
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
from inferctl.validate.interconnect import (
    plant_from_delta_ss,
    uncertain_plant,
    weighted_interconnection,
)

__all__ = [
    "DeltaPair",
    "DualYoula",
    "Shaping",
    "YoulaGrid",
    "closed_loop_column",
    "delta_from_plant",
    "dual_youla",
    "dual_youla_identified",
    "plant_from_delta",
    "plant_from_delta_ss",
    "uncertain_plant",
    "weighted_interconnection",
    "youla_grid",
]
