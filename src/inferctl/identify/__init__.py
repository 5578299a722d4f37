"""Control-relevant coprime-factor identification (thesis Ch. 4).

- :func:`identify_control_relevant`: the method on the user's own closed-loop FRF, ``K_exp``
  and weights (factors, order scan, fit), in the coordinates of the shaped plant.
- :func:`control_relevant_factors`, :func:`model_factors`: eq. (4.8) for data and models.
- :func:`fit_control_relevant`: RMFD fit of eq. (4.9)/(4.10) (SK + Levenberg-Marquardt +
  Lawson + minimax polish), options :class:`FitOptions`, :class:`LawsonOptions`,
  :class:`PolishOptions`.
- :func:`select_order`: criterion against order, rule :class:`OrderRule`.
- :func:`arnoldi_basis`: orthonormal polynomial basis on the data.
- MIMO (issue 20, ``docs/mimo.md``): :func:`mimo_control_relevant_factors` (eq. (4.8) for
  ``m`` inputs), :func:`fit_mimo_control_relevant` (common-degree RMFD, Lawson + SK + LM),
  :func:`select_mimo_order`, :func:`pair_diagnostics`.

Derivations: ``docs/identification.md``.
"""

from inferctl.identify.basis import OrthonormalBasis, arnoldi_basis
from inferctl.identify.control_relevant import (
    ControlRelevantIdentification,
    IdentificationOptions,
    controller_row,
    criterion_row,
    identify_control_relevant,
    model_factors_shaped,
    shaped_closed_loop,
    shaping_rows,
)
from inferctl.identify.crfactors import CRFactors, control_relevant_factors, model_factors
from inferctl.identify.diagnostics import equiripple, local_maxima
from inferctl.identify.fit import CRFit, FitOptions, fit_control_relevant
from inferctl.identify.lawson import LawsonOptions, LawsonResult, lawson_fit
from inferctl.identify.mimo_crfactors import MimoCRSetup, mimo_control_relevant_factors
from inferctl.identify.mimo_fit import (
    MimoCRFit,
    MimoFitOptions,
    MimoOrderScan,
    PairDiagnostics,
    fit_mimo_control_relevant,
    pair_diagnostics,
    select_mimo_order,
)
from inferctl.identify.model import ClosedLoopCheck, closed_loop_check, coprime_factors_ss
from inferctl.identify.order import OrderRule, OrderSelection, select_order
from inferctl.identify.polish import PolishOptions, minimax_polish
from inferctl.identify.rational import RationalProblem
from inferctl.identify.rmfd import build_problem

__all__ = [
    "CRFactors",
    "CRFit",
    "ClosedLoopCheck",
    "ControlRelevantIdentification",
    "FitOptions",
    "IdentificationOptions",
    "LawsonOptions",
    "LawsonResult",
    "MimoCRFit",
    "MimoCRSetup",
    "MimoFitOptions",
    "MimoOrderScan",
    "OrderRule",
    "OrderSelection",
    "OrthonormalBasis",
    "PairDiagnostics",
    "PolishOptions",
    "RationalProblem",
    "arnoldi_basis",
    "build_problem",
    "closed_loop_check",
    "control_relevant_factors",
    "controller_row",
    "coprime_factors_ss",
    "criterion_row",
    "equiripple",
    "fit_control_relevant",
    "fit_mimo_control_relevant",
    "identify_control_relevant",
    "lawson_fit",
    "local_maxima",
    "mimo_control_relevant_factors",
    "minimax_polish",
    "model_factors",
    "model_factors_shaped",
    "pair_diagnostics",
    "select_mimo_order",
    "select_order",
    "shaped_closed_loop",
    "shaping_rows",
]
