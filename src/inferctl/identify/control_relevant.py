"""Control-relevant identification on the user's own data (thesis Ch. 4, Sec. 4.3-4.5).

:func:`identify_control_relevant` is the method as one call, in the coordinates of the
shaped plant: the criterion (4.9) must use the same weights as the synthesis (triangle
inequality (4.3)), and the synthesis works on ``Gs = diag(alpha, 1) [Gz; Gy] W1`` (eq.
(4.18), (4.20)) with the shaped controller ``Ks = W1^{-1} K``.  In those coordinates the
closed-loop data from the shaped input are ``[alpha Gz W1 S; Gy W1 S; S]`` (no division
by open-loop data: ``W1`` is a known filter), the controller row is ``[beta1 Ks, Ks, 1]``,
and its co-inner factorization gives ``De``, ``Ne2`` (Sec. 4.3).  The *unshaped* plant
``G = [C; B] / A`` is fitted, with the shaping ``diag(alpha W1, W1, 1)`` folded into the
problem (:func:`~inferctl.identify.rmfd.build_problem`); ``docs/identification.md``,
Sec. "Shaped coordinates".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.kexp import ExperimentalController
from inferctl.design.loop_controller import InLoopController, LoopController, two_dof_of
from inferctl.design.problems import shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.experiment.frf import ClosedLoopFRF
from inferctl.identify.crfactors import CRFactors, control_relevant_factors, model_factors
from inferctl.identify.fit import CRFit, FitOptions, fit_control_relevant
from inferctl.identify.lawson import LawsonOptions
from inferctl.identify.order import OrderRule, OrderSelection, select_order
from inferctl.lti.coprime import LeftCoprime, coinner_lcf
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete, same_timebase, timebase_of

__all__ = [
    "ControlRelevantIdentification",
    "IdentificationOptions",
    "controller_row",
    "criterion_row",
    "identify_control_relevant",
    "model_factors_shaped",
    "shaped_closed_loop",
    "shaping_rows",
    "two_dof_row",
]

#: Output names of the identified model.
_OUTPUTS = ("z", "y")


def _scan_default() -> FitOptions:
    return FitOptions(lawson=LawsonOptions(n_lawson=50))


@dataclass(frozen=True)
class IdentificationOptions:
    """Options of :func:`identify_control_relevant`.

    Attributes
    ----------
    order_range : tuple of int or None
        ``(lo, hi)``: orders of the order scan (:func:`~inferctl.identify.order.select_order`),
        needed for ``order="auto"``; ``None`` skips the scan for a fixed order.
    fit : FitOptions
        Options of the final fit (thesis: 50 Lawson iterations).
    scan : FitOptions
        Options of the fits of the order scan (default: at most 50 Lawson iterations each, stopped
        by the convergence test of :class:`~inferctl.identify.lawson_update.LawsonOptions`).
    rule : OrderRule
        Order-selection rule (factor 1.2 of the best error, stabilized by ``K_exp``).
    """

    order_range: tuple[int, int] | None = (5, 14)
    fit: FitOptions = field(default_factory=FitOptions)
    scan: FitOptions = field(default_factory=_scan_default)
    rule: OrderRule = field(default_factory=OrderRule)

    def __post_init__(self) -> None:
        r = self.order_range
        if r is not None:
            if len(r) != 2 or not 1 <= int(r[0]) <= int(r[1]):
                raise DataError(f"order_range must be (lo, hi) with 1 <= lo <= hi, got {r!r}")
            object.__setattr__(self, "order_range", (int(r[0]), int(r[1])))


@dataclass(frozen=True, eq=False)
class ControlRelevantIdentification:
    """Result of :func:`identify_control_relevant`.

    Attributes
    ----------
    fit : CRFit
        The fit at the chosen order (``fit.model`` is the model ``u -> [z, y]``).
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
    orders : ndarray of int
        Orders of the scan (the fixed order alone without a scan).
    order_errors : ndarray
        Grid H-infinity fit error per order.
    order_stable : list of bool or None
        Stability of each order's fit under ``K_exp``.
    order_reason : str
        Why the order was chosen.
    plant_model_frf : FrequencyResponse
        The model's ``[Gz; Gy]`` on the grid (Fig. 4.17).
    order_restarted, order_non_monotone : tuple of int
        Orders of the scan refitted from other starts, and those still worse than a lower
        order (:class:`~inferctl.identify.order.OrderSelection`).
    order_stop_reasons : tuple of str or None
        Why Lawson's iteration stopped for each order of the scan (``"cap"``: iteration cap
        reached while improving; ``None``: not fitted).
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
    order_restarted: tuple[int, ...] = ()
    order_non_monotone: tuple[int, ...] = ()
    order_stop_reasons: tuple[str | None, ...] = ()

    @property
    def model(self) -> control.StateSpace:
        """The identified model ``u -> [z, y]`` (time base of the data)."""
        return self.fit.model


def shaped_closed_loop(cl: FrequencyResponse, shaping: NDArray[np.complex128]) -> FrequencyResponse:
    """Scale the rows of ``[Gz S; Gy S; S]`` by ``diag(alpha W1, W1, 1)``, covariance included.

    Parameters
    ----------
    cl : FrequencyResponse
        Closed-loop FRF ``r_u -> [z, y, u]``.
    shaping : ndarray, shape (n_freq, 3)
        Row scaling per frequency (:func:`shaping_rows`).

    Returns
    -------
    FrequencyResponse
        The shaped closed loop (same grid, names and time base).
    """
    d = cl.data * shaping[:, :, None]
    cov = None
    if cl.covariance is not None:
        cov = shaping[:, :, None] * cl.covariance * np.conj(shaping[:, None, :])
    return FrequencyResponse(cl.omega_rad_s, d, cl.outputs, cl.inputs, cl.timebase, cov)


def controller_row(Ks: control.StateSpace, beta1: float) -> control.StateSpace:
    """Return ``H = [beta1 Ks, Ks, 1]`` (inputs ``[r_z, r_y, r_u]``), the row of Sec. 4.3 with ``V``.

    Parameters
    ----------
    Ks : control.StateSpace
        Shaped SISO controller.
    beta1 : float
        Weight of ``r_z`` (``V = diag(beta1, 1, 1)``).

    Returns
    -------
    control.StateSpace
        One output ``h``, the states of ``Ks``.
    """
    A, B, C, D = (np.asarray(m) for m in (Ks.A, Ks.B, Ks.C, Ks.D))
    # one state vector: the three columns share the dynamics of Ks
    Bh = np.hstack([beta1 * B, B, np.zeros_like(B)])
    Dh = np.hstack([beta1 * D, D, np.ones_like(D)])
    return control.ss(A, Bh, C, Dh, Ks.dt, inputs=["r_z", "r_y", "r_u"], outputs=["h"])


def two_dof_row(Ks2: control.StateSpace, beta1: float) -> control.StateSpace:
    """Return ``H = [beta1 K1s, K2s, 1]`` of a shaped two-degree-of-freedom controller ``[K1s, K2s]``.

    The nine-block closed loop with ``u = K1 r_z + K2 (r_y - y) + r_u`` is
    ``[Gz; Gy; 1] S [K1, K2, 1]`` with ``S = (1 + K2 Gy)^{-1}`` (eq. (3.13) with the controller
    of Sec. 3.3), so with ``V = diag(beta1, 1, 1)`` the row of Sec. 4.3 is this one; for
    ``K1 = K2`` it is :func:`controller_row`.  The experiments measure ``S`` of the loop part
    ``K2`` alone (``r_z = 0``), which is the ``S`` of this closed loop.

    Parameters
    ----------
    Ks2 : control.StateSpace
        Shaped 1x2 controller ``W1^{-1} [K1, K2]`` (inputs ``[r_z, e_y]``, shared states).
    beta1 : float
        Weight of ``r_z``.

    Returns
    -------
    control.StateSpace
        One output ``h``, inputs ``[r_z, r_y, r_u]``, the states of ``Ks2``.
    """
    A, B, C, D = (np.asarray(m) for m in (Ks2.A, Ks2.B, Ks2.C, Ks2.D))
    if B.shape[1] != 2 or C.shape[0] != 1:
        raise DataError(f"a two-degree-of-freedom controller is 1x2 ([r_z, e_y] -> u), got "
                        f"{C.shape[0]}x{B.shape[1]}")
    Bh = np.hstack([beta1 * B[:, :1], B[:, 1:], np.zeros((A.shape[0], 1))])
    Dh = np.hstack([beta1 * D[:, :1], D[:, 1:], np.ones((1, 1))])
    return control.ss(A, Bh, C, Dh, Ks2.dt, inputs=["r_z", "r_y", "r_u"], outputs=["h"])


def criterion_row(K_exp: InLoopController | control.LTI, weights: Weights, *,
                  Ks: control.StateSpace | None = None) -> control.StateSpace:
    """Return the controller row ``H`` of the criterion (Sec. 4.3) for the controller of the data.

    ``[beta1 Ks, Ks, 1]`` (:func:`controller_row`) for a one-degree-of-freedom controller (eq.
    (4.19) ``K_exp``: ``u = K (r - y)``), and ``[beta1 K1s, K2s, 1]`` (:func:`two_dof_row`) for a
    loop controller that carries its two-degree-of-freedom ``[K1, K2]`` (an iteration's step,
    issue 21): then the criterion weights the model error as the nine-block design does with
    that controller, the reference part included.

    Parameters
    ----------
    K_exp : ExperimentalController, LoopController or control.LTI
        The controller of the experiment.
    weights : Weights
        The synthesis weights (``W1``, ``beta1``).
    Ks : control.StateSpace, optional
        The shaped loop controller ``W1^{-1} K`` if already formed (one-degree-of-freedom case).

    Returns
    -------
    control.StateSpace
        The row ``H`` (inputs ``[r_z, r_y, r_u]``).
    """
    K12 = two_dof_of(K_exp) if isinstance(K_exp, LoopController) else None
    if K12 is not None:
        return two_dof_row(control.ss(shaped_controller(K12, weights)), weights.beta1)
    if Ks is None:
        K = K_exp.K_discrete if isinstance(K_exp, (ExperimentalController, LoopController)) else K_exp
        Ks = shaped_controller(K, weights)
    return controller_row(Ks, weights.beta1)


def shaping_rows(
    weights: Weights, omega_rad_s: NDArray[np.float64], ts_s: float | None
) -> NDArray[np.complex128]:
    """Return ``diag(alpha W1, W1, 1)`` on a grid, one row per frequency (eq. (4.18), (4.20)).

    Parameters
    ----------
    weights : Weights
        The synthesis weights.
    omega_rad_s : ndarray
        Grid in rad/s.
    ts_s : float or None
        Sampling time of the (Tustin) ``W1``; ``None`` for continuous time.

    Returns
    -------
    ndarray, shape (n_freq, 3)
    """
    w1 = weights.w1_freqresp(omega_rad_s, ts_s)
    return np.stack([weights.alpha * w1, w1, np.ones_like(w1)], axis=1)


def _closed_loop_data(frf: FrequencyResponse | ClosedLoopFRF, K: control.LTI) -> FrequencyResponse:
    """Return the closed-loop FRF ``r_u -> [z, y, u]`` (a plant FRF ``u -> [z, y]`` is closed with ``K``)."""
    if isinstance(frf, ClosedLoopFRF):
        return frf.closed_loop
    if not isinstance(frf, FrequencyResponse):
        raise DataError(
            f"frf must be a FrequencyResponse (closed loop r_u -> [z, y, u] or plant u -> [z, y]) "
            f"or an experiment's ClosedLoopFRF, got {type(frf).__name__}"
        )
    if frf.shape != (2, 1):
        return frf
    # plant data: [Gz S; Gy S; S] with S = 1 / (1 + K Gy) (u = -K y + r_u); no covariance
    Kf = FrequencyResponse.from_system(K, frf.omega_rad_s).data[:, 0, 0]
    G = frf.data[:, :, 0]
    S = 1.0 / (1.0 + Kf * G[:, 1])
    data = np.stack([G[:, 0] * S, G[:, 1] * S, S], axis=1)[:, :, None]
    return frf.with_data(data, outputs=("z", "y", "u"), inputs=("r_u",))


def _controller(
    K_exp: InLoopController | control.LTI, frf: FrequencyResponse | ClosedLoopFRF
) -> tuple[control.LTI, float | None]:
    """Return the controller and the sampling time of ``W1``, checked against the data's time base."""
    ts: float | None
    K: control.LTI
    if isinstance(K_exp, (ExperimentalController, LoopController)):
        K, ts = K_exp.K_discrete, K_exp.ts_s
    elif isinstance(K_exp, control.LTI):
        K = K_exp
        tb = timebase_of(K)
        ts = tb.ts_s if isinstance(tb, Discrete) else None
    else:
        raise DataError(f"K_exp must be a python-control system, an ExperimentalController or a "
                        f"LoopController, got {type(K_exp).__name__}")
    tb_data = frf.closed_loop.timebase if isinstance(frf, ClosedLoopFRF) else getattr(frf, "timebase", None)
    if tb_data is not None and not same_timebase(timebase_of(K), tb_data):
        raise DataError(f"K_exp has time base {timebase_of(K)} but the FRF has {tb_data}; "
                        "use the controller of the experiment")
    return K, ts


def _order_scan(
    factors: CRFactors, De: FrequencyResponse, Ne2: FrequencyResponse, K: control.LTI,
    shaping: NDArray[np.complex128], options: IdentificationOptions,
    progress: Callable[[float, float], None] | None,
) -> OrderSelection | None:
    if options.order_range is None:
        return None
    lo, hi = options.order_range
    return select_order(factors, De, Ne2, 1.0, orders=range(lo, hi + 1), options=options.scan,
                        rule=options.rule, K_exp=K, shaping=shaping, output_names=list(_OUTPUTS),
                        progress=progress)


def identify_control_relevant(
    frf: FrequencyResponse | ClosedLoopFRF,
    K_exp: InLoopController | control.LTI,
    weights: Weights,
    order: int | Literal["auto"] = "auto",
    options: IdentificationOptions | None = None,
    *,
    progress: Callable[[float, float], None] | None = None,
) -> ControlRelevantIdentification:
    """Identify a control-relevant model from closed-loop data (Sec. 4.4): factors (4.8), fit (4.9)-(4.10).

    Parameters
    ----------
    frf : FrequencyResponse or ClosedLoopFRF
        Closed-loop FRF ``r_u -> [z, y, u]`` (``[Gz S; Gy S; S]``) of an experiment with
        ``K_exp`` (shape (3, 1), or more inputs of which ``r_u`` is used, covariance
        propagated), the experiment's :class:`~inferctl.experiment.frf.ClosedLoopFRF`, or a
        plant FRF ``u -> [z, y]`` (shape (2, 1)), closed here with ``K_exp`` (no covariance).
    K_exp : ExperimentalController, LoopController or control.LTI
        The controller of the experiment (``u = -K y``; eq. (4.19) ``K_exp`` or any other), same
        time base as ``frf``.
    weights : Weights
        The weights of the synthesis (``W1``, ``alpha``, ``beta1``, ``beta2``).
    order : int or "auto"
        Model order (thesis: 9), or ``"auto"``: the smallest order of the scan over
        ``options.order_range`` whose grid H-infinity fit error is within ``options.rule``
        of the best, stabilized by ``K_exp``.
    options : IdentificationOptions, optional
        Scan range, fit options, selection rule (default :class:`IdentificationOptions`).
    progress : callable, optional
        ``progress(done, total)``, called per fitted order of the scan.

    Returns
    -------
    ControlRelevantIdentification
        The fit (``.model``, ``.fit``), the factors, ``De``/``Ne2`` and the order scan.

    Raises
    ------
    DataError
        ``order="auto"`` without ``order_range``, time bases that differ, or the errors of
        :func:`~inferctl.identify.fit.fit_control_relevant`.
    ShapeError
        Data of the wrong shape.

    Examples
    --------
    A second-order plant under ``K_exp(z) = 0.3 (z - 0.5) / (z - 0.2)``, ``W1 = 1``:

    >>> import control
    >>> import numpy as np
    >>> from inferctl.design.weights import Weights
    >>> from inferctl.identify import IdentificationOptions, identify_control_relevant
    >>> from inferctl.lti.frd import FrequencyResponse
    >>> ts = 1e-3
    >>> G = control.ss([[1.6, -0.8], [1.0, 0.0]], [[1.0], [0.0]],
    ...                [[0.1, 0.05], [0.2, -0.1]], [[0.0], [0.0]], dt=ts)
    >>> K = control.ss(control.tf([0.3, -0.15], [1.0, -0.2], ts))
    >>> om = 2 * np.pi * np.linspace(1.0, 499.0, 200)
    >>> Gf = FrequencyResponse.from_system(G, om).data[:, :, 0]
    >>> S = 1.0 / (1.0 + FrequencyResponse.from_system(K, om).data[:, 0, 0] * Gf[:, 1])
    >>> cl = FrequencyResponse.from_system(G, om).with_data(
    ...     np.stack([Gf[:, 0] * S, Gf[:, 1] * S, S], 1)[:, :, None],
    ...     outputs=("z", "y", "u"), inputs=("r_u",))
    >>> res = identify_control_relevant(cl, K, Weights(w1=control.tf(1.0, 1.0)),
    ...                                 options=IdentificationOptions(order_range=(1, 3)))
    >>> res.fit.order, res.orders.tolist()
    (2, [1, 2, 3])
    >>> bool(res.fit.hinf_fit_error < 1e-9), res.fit.stable_under_K_exp
    (True, True)
    """
    opts = IdentificationOptions() if options is None else options
    if order != "auto" and (isinstance(order, bool) or not isinstance(order, (int, np.integer))
                            or order < 1):
        raise DataError(f"order must be a positive integer or 'auto', got {order!r}")
    if order == "auto" and opts.order_range is None:
        raise DataError("order = 'auto' needs an order range (options.order_range = (lo, hi))")
    K, ts = _controller(K_exp, frf)
    cl = _closed_loop_data(frf, K)
    om = cl.omega_rad_s
    Ks = shaped_controller(K, weights)
    lcf = coinner_lcf(criterion_row(K_exp, weights, Ks=Ks))
    resp = lcf.response(om)
    De = resp.M
    Ne2 = resp.N[:, "r_y"] if "r_y" in resp.N.inputs else resp.N.sel(slice(None), [1])
    shaping = shaping_rows(weights, om, ts)
    factors = control_relevant_factors(shaped_closed_loop(cl, shaping), De,
                                       W=np.diag([weights.beta2, 1.0, 1.0]))
    sel = _order_scan(factors, De, Ne2, K, shaping, opts, progress)
    n = int(sel.chosen_order) if order == "auto" and sel is not None else int(order)
    fit = fit_control_relevant(factors, De, Ne2, 1.0, order=n, options=opts.fit, K_exp=K,
                               shaping=shaping, output_names=list(_OUTPUTS))
    if sel is not None:
        orders, errs, stab = sel.orders, sel.hinf_fit_error, sel.stable_under_K_exp
        reason = sel.reason + ("" if order == "auto" else f"; the configured order {n} is used")
    else:
        orders, errs, stab, reason = (np.array([n]), np.array([fit.hinf_fit_error]),
                                      [fit.stable_under_K_exp], "fixed order")
    plant_frf = FrequencyResponse.from_system(fit.model, om, outputs=_OUTPUTS, inputs=("u",))
    return ControlRelevantIdentification(
        fit, factors, De, Ne2, lcf, Ks, shaping, np.asarray(orders), np.asarray(errs), list(stab),
        reason, plant_frf, () if sel is None else sel.restarted,
        () if sel is None else sel.non_monotone,
        () if sel is None else tuple(None if int(k) not in sel.fits
                                     else sel.fits[int(k)].stop_reason for k in sel.orders))


def model_factors_shaped(
    result: ControlRelevantIdentification, G: control.LTI | FrequencyResponse
) -> FrequencyResponse:
    """Control-relevant factors of another plant (e.g. the true plant) in the same coordinates.

    Parameters
    ----------
    result : ControlRelevantIdentification
        An identification (its grid, shaping, ``De`` and ``Ne2`` are used).
    G : control.LTI or FrequencyResponse
        Plant ``u -> [z, y]``.

    Returns
    -------
    FrequencyResponse
        ``[Nz; Ny; D]`` of ``diag(alpha W1, W1) G`` (eq. (4.8)).
    """
    om = result.factors.data.omega_rad_s
    Gf = G if isinstance(G, FrequencyResponse) else FrequencyResponse.from_system(G, om)
    Gs = Gf.with_data(Gf.data * result.shaping[:, :2, None], outputs=Gf.outputs, inputs=Gf.inputs)
    return model_factors(Gs, result.De, result.Ne2, 1.0)
