"""Control-relevant identification stage (thesis Ch. 4) in the coordinates of the shaped plant.

The criterion (4.9) must use the same weights as the synthesis (triangle inequality 4.3),
and the synthesis works on the shaped plant ``Gs = diag(alpha, 1) [Gz; Gy] W1`` (eq. 4.18,
4.20) with the shaped controller ``Ks = W1^{-1} K``.  In those coordinates the closed-loop
data from the shaped input are ``[alpha Gz W1 S; Gy W1 S; S]`` (no division by open-loop
data: ``W1`` is a known filter), the controller row is ``[beta1 Ks, Ks, 1]``, and the
co-inner factorization of that row gives ``De``, ``Ne2`` (Sec. 4.3).  The *unshaped* plant
``G = [C; B] / A`` is fitted, with the shaping ``diag(alpha W1, W1, 1)`` folded into the
problem (:func:`inferctl.identify.fit.build_problem`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.kexp import ExperimentalController
from inferctl.design.problems import shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.identify import CRFactors, CRFit, control_relevant_factors, fit_control_relevant, select_order
from inferctl.identify.crfactors import model_factors
from inferctl.lti.coprime import LeftCoprime, coinner_lcf
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.stages import IdentificationExperiment


@dataclass(frozen=True, eq=False)
class IdentificationStage:
    """Result of the identification stage.

    Attributes
    ----------
    fit : CRFit
        The fit at the chosen order (``fit.model_`` is the discrete model ``u -> [z, y]``).
    factors : CRFactors
        Control-relevant coprime factors of the data, shaped coordinates (Fig. 4.13).
    De, Ne2 : FrequencyResponse
        Blocks of the co-inner LCF of ``[beta1 Ks, Ks, 1]`` on the grid.
    lcf : LeftCoprime
        That factorization in state space.
    Ks_exp : control.StateSpace
        Shaped experimental controller ``W1^{-1} K_exp``.
    shaping : ndarray, shape (n_freq, 3)
        ``diag(alpha W1, W1, 1)`` on the grid.
    orders, order_errors, order_stable : ndarray / list
        Order selection: H-infinity fit error per order and stability under ``K_exp``.
    order_reason : str
        Why the order was chosen.
    plant_model_frf : FrequencyResponse
        The model's ``[Gz; Gy]`` on the grid (Fig. 4.17).
    """

    fit: CRFit
    factors: CRFactors
    De: FrequencyResponse
    Ne2: FrequencyResponse
    lcf: LeftCoprime
    Ks_exp: control.StateSpace
    shaping: NDArray[np.complex128]
    orders: NDArray[np.int_]
    order_errors: NDArray[np.float64]
    order_stable: list[bool | None]
    order_reason: str
    plant_model_frf: FrequencyResponse

    @property
    def model(self) -> control.StateSpace:
        """The identified discrete-time model ``u -> [z, y]``."""
        return self.fit.model_


def shaped_closed_loop(cl: FrequencyResponse, shaping: NDArray[np.complex128]) -> FrequencyResponse:
    """Rows of ``[Gz S; Gy S; S]`` scaled by ``diag(alpha W1, W1, 1)``, covariance included."""
    d = cl.data * shaping[:, :, None]
    cov = None
    if cl.covariance is not None:
        cov = shaping[:, :, None] * cl.covariance * np.conj(shaping[:, None, :])
    return FrequencyResponse(cl.omega_rad_s, d, cl.outputs, cl.inputs, cl.timebase, cov)


def controller_row(Ks: control.StateSpace, beta1: float) -> control.StateSpace:
    """``H = [beta1 Ks, Ks, 1]`` (inputs ``[r_z, r_y, r_u]``), the row of Sec. 4.3 with ``V``."""
    A, B, C, D = (np.asarray(m) for m in (Ks.A, Ks.B, Ks.C, Ks.D))
    # one state vector: the three columns share the dynamics of Ks
    Bh = np.hstack([beta1 * B, B, np.zeros_like(B)])
    Dh = np.hstack([beta1 * D, D, np.ones_like(D)])
    return control.ss(A, Bh, C, Dh, Ks.dt, inputs=["r_z", "r_y", "r_u"], outputs=["h"])


def identification_stage(
    exp: IdentificationExperiment,
    kexp: ExperimentalController,
    weights: Weights,
    *,
    order: int | str,
    n_lawson: int,
    order_range: tuple[int, int] | None,
    progress: Callable[[float, float], None] | None = None,
) -> IdentificationStage:
    """Identify the control-relevant model (Sec. 4.4): factors (4.8), fit (4.9)-(4.10).

    Parameters
    ----------
    exp : IdentificationExperiment
        Closed-loop FRF of the experiment with ``K_exp``.
    kexp : ExperimentalController
        The controller used in the experiment (discrete, at the twin's rate).
    weights : Weights
        The weights of the synthesis (same ``W1`` gain).
    order : int or "auto"
        Model order (thesis: 9), or ``"auto"``: the order chosen by the order scan
        (:func:`~inferctl.identify.select_order`: the smallest order whose H-infinity fit error
        is within a factor 1.2 of the best over ``order_range``, stabilized by ``K_exp``).
    n_lawson : int
        Lawson iterations (thesis: 50).
    order_range : tuple of int, optional
        ``(lo, hi)`` orders for the order-selection diagnostic (fits with 20 Lawson
        iterations each).
    progress : callable, optional
        ``progress(done, total)``, called per fitted order.
    """
    cl = exp.frf.closed_loop
    om = cl.omega_rad_s
    ts = kexp.ts_s
    Kd = kexp.K_discrete
    Ks = shaped_controller(Kd, weights)
    lcf = coinner_lcf(controller_row(Ks, weights.beta1))
    resp = lcf.response(om)
    De = resp.M
    Ne2 = resp.N[:, "r_y"] if "r_y" in resp.N.inputs else resp.N.sel(slice(None), [1])
    w1 = weights.w1_freqresp(om, ts)
    shaping = np.stack([weights.alpha * w1, w1, np.ones_like(w1)], axis=1)
    factors = control_relevant_factors(shaped_closed_loop(cl, shaping), De,
                                       W=np.diag([weights.beta2, 1.0, 1.0]))
    sel = None
    if order_range is not None:
        lo, hi = order_range
        sel = select_order(factors, De, Ne2, 1.0, orders=range(lo, hi + 1), K_exp=Kd,
                           shaping=shaping, n_lawson=20, output_names=["z", "y"], progress=progress)
    if order == "auto":
        if sel is None:
            raise DataError("identification.order = 'auto' needs identification.order_range")
        n = int(sel.chosen_order)
    else:
        n = int(order)
    fit = fit_control_relevant(factors, De, Ne2, 1.0, order=n, n_lawson=n_lawson, K_exp=Kd,
                               shaping=shaping, output_names=["z", "y"])
    if sel is not None:
        orders, errs, stab = sel.orders, sel.hinf_fit_error, sel.stable_under_K_exp
        reason = sel.reason + ("" if order == "auto" else f"; the configured order {n} is used")
    else:
        orders, errs, stab, reason = (np.array([n]), np.array([fit.hinf_fit_error_]),
                                      [fit.stable_under_K_exp_], "fixed order")
    plant_frf = FrequencyResponse.from_system(fit.model_, om, outputs=("z", "y"), inputs=("u",))
    return IdentificationStage(fit, factors, De, Ne2, lcf, Ks, shaping, np.asarray(orders),
                               np.asarray(errs), list(stab), reason, plant_frf)


def model_factors_shaped(stage: IdentificationStage, G: control.LTI | FrequencyResponse) -> FrequencyResponse:
    """Control-relevant factors of another plant (e.g. the twin's truth) in the same coordinates."""
    om = stage.factors.data.omega_rad_s
    Gf = G if isinstance(G, FrequencyResponse) else FrequencyResponse.from_system(G, om)
    Gs = Gf.with_data(Gf.data * stage.shaping[:, :2, None], outputs=Gf.outputs, inputs=Gf.inputs)
    return model_factors(Gs, stage.De, stage.Ne2, 1.0)
