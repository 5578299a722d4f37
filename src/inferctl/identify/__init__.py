"""Control-relevant coprime-factor identification (thesis Ch. 4).

- :func:`control_relevant_factors`, :func:`model_factors`: eq. (4.8) for data and models.
- :func:`fit_control_relevant`: RMFD fit of eq. (4.9)/(4.10) (SK + Gauss-Newton + Lawson).
- :func:`select_order`: criterion against order.
- :func:`arnoldi_basis`: orthonormal polynomial basis on the data.
"""

from inferctl.identify.basis import OrthonormalBasis, arnoldi_basis
from inferctl.identify.crfactors import CRFactors, control_relevant_factors, model_factors
from inferctl.identify.fit import CRFit, fit_control_relevant
from inferctl.identify.lawson import RationalProblem, lawson_fit
from inferctl.identify.model import ClosedLoopCheck, closed_loop_check, coprime_factors_ss
from inferctl.identify.order import OrderSelection, select_order

__all__ = [
    "CRFactors",
    "CRFit",
    "ClosedLoopCheck",
    "OrderSelection",
    "OrthonormalBasis",
    "RationalProblem",
    "arnoldi_basis",
    "closed_loop_check",
    "control_relevant_factors",
    "coprime_factors_ss",
    "fit_control_relevant",
    "lawson_fit",
    "model_factors",
    "select_order",
]
