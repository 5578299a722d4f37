"""Generalized plants of the control problems and the shaped <-> final controller maps.

The thesis's two problems are built on the *shaped* plant (eq. 4.18, 4.20)
``Gs = diag(alpha, 1) [Gz; Gy] W1``, so that synthesis returns a shaped controller ``K_s`` and the
final controller is ``K = W1 K_s`` (Sec. 4.5.1).  Signal orders (CONVENTIONS):

* four-block ``P4`` (:func:`four_block_plant`): inputs ``[r_y, r_u, u_s]``, outputs
  ``[y, u, e]`` with ``e = r_y - y`` (eq. 3.4 with ``Gy`` replaced by ``Gy W1``);
  ``F_l(P4, K_s) = [Gy W1; 1] S [K_s 1]``.
* nine-block ``P9`` (:func:`nine_block_plant`): inputs ``[r_z, r_y, r_u, u_s]``, outputs
  ``[e_z, y, u, r_z, r_y - y]``, i.e. eq. (3.12) with the measurements permuted to
  ``[r_z; r_y - y]`` so that ``K_s = [K_s1 K_s2]`` acts as in eq. (3.13); ``Tr`` multiplied by
  ``alpha`` (Sec. 4.5.2); ``W = diag(beta2, 1, 1)`` and ``V = diag(beta1, 1, 1)`` folded in, so
  ``F_l(P9, K_s) = W ([alpha Gz W1; Gy W1; 1] S [K_s1 K_s2 1] - diag(alpha Tr, 0, 0)) V``
  with ``S = (1 + K_2 Gy)^{-1}`` and ``K = W1 K_s``.

A generic S/KS/T mixed-sensitivity builder for any plant is
:func:`inferctl.design.mixed_sensitivity.mixed_sensitivity_plant`; the generic loop-shaping plant
without weights is :func:`inferctl.design.loopshaping.loop_shaping_plant`.  The criteria
``J4``, ``J9`` and the closed loops are in :mod:`inferctl.design.criteria`.  Weights are
discretized (Tustin, see :mod:`inferctl.design.weights`) at the plant's sampling time when the
plant is discrete.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.shaped_ss import strip_weight
from inferctl.design.tracking import dc_ratio, measurement_transform
from inferctl.design.weights import Weights, discretize
from inferctl.errors import AssumptionError, ConvergenceError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.ssops import ss_data
from inferctl.lti.stability import StabilityResult, stability_of_matrix
from inferctl.lti.timebase import Discrete, TimeBase, timebase_of

__all__ = [
    "as_controller_12",
    "as_ss",
    "final_controller",
    "four_block_plant",
    "inferential_loop",
    "inferential_loop_stability",
    "nine_block_plant",
    "reference_block",
    "shaped_controller",
    "standard_controller",
    "synthesis_form",
    "tracking_kappa",
]


# ---------------------------------------------------------------------- helpers
def _ts(tb: TimeBase) -> float | None:
    return tb.ts_s if isinstance(tb, Discrete) else None


def as_ss(sys: object, name: str, dt: float | None = None) -> control.StateSpace:
    """Return a system or a gain matrix as ``control.StateSpace``.

    Parameters
    ----------
    sys : control.LTI or array_like
        System or static gain.
    name : str
        Argument name for error messages.
    dt : float, optional
        python-control time base of a static gain (default continuous).

    Returns
    -------
    control.StateSpace
        The system.

    Raises
    ------
    ShapeError
        If ``sys`` is neither a system nor a 2-D gain.
    """
    if isinstance(sys, control.StateSpace):
        return sys
    if isinstance(sys, control.TransferFunction):
        return control.ss(sys)
    arr = np.atleast_2d(np.asarray(sys, dtype=float))
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a python-control system or a gain matrix, got {arr.shape}")
    return control.ss([], [], [], arr, dt if dt is not None else 0)


def _plant_blocks(G: control.LTI) -> control.StateSpace:
    G = as_ss(G, "G")
    if G.ninputs != 1 or G.noutputs != 2:
        raise ShapeError(
            f"G must be the 2x1 plant [Gz; Gy] (input u, outputs z, y), got {G.noutputs}x{G.ninputs}"
        )
    return G


def _wrap(dyn: control.StateSpace, Mi: NDArray, Mo_dyn: NDArray, Mo_dir: NDArray) -> control.StateSpace:
    """``y = Mo_dyn dyn(Mi x) + Mo_dir x`` as one state-space system."""
    A, B, C, D = ss_data(dyn)
    return control.ss(A, B @ Mi, Mo_dyn @ C, Mo_dyn @ D @ Mi + Mo_dir, dyn.dt)


def as_controller_12(K: control.LTI, dt: float | None) -> control.StateSpace:
    """Return a controller as 1x2 ``[K1 K2]``; a SISO ``K`` becomes ``[K K]`` (same states).

    Parameters
    ----------
    K : control.StateSpace, control.TransferFunction or gain
        SISO or 1x2 controller (inputs ``[r_z, e_y]``).
    dt : float or None
        python-control time base for a static gain.

    Returns
    -------
    control.StateSpace
        The 1x2 controller.

    Raises
    ------
    ShapeError
        If ``K`` is neither SISO nor 1x2.
    """
    Kss = as_ss(K, "K", dt)
    if Kss.noutputs != 1 or Kss.ninputs not in (1, 2):
        raise ShapeError(f"K must be SISO or 1x2 [K1 K2], got {Kss.noutputs}x{Kss.ninputs}")
    if Kss.ninputs == 1:
        A, B, C, D = ss_data(Kss)
        Kss = control.ss(A, np.hstack([B, B]), C, np.hstack([D, D]), Kss.dt)
    return Kss


# ---------------------------------------------------------------------- generalized plants
def four_block_plant(G: control.LTI, weights: Weights) -> GeneralizedPlant:
    """Four-block generalized plant (eq. 3.4) on the shaped plant ``Gs = Gy W1`` (eq. 4.18).

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` (2x1, only ``Gy`` is used) or ``Gy`` (1x1), continuous or discrete.
    weights : Weights
        Only ``W1`` enters (``W2 = 1``, ``W = V = I`` for the four-block problem).

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_y, r_u, u_s]``, outputs ``[y, u, e]``.

    Raises
    ------
    ShapeError
        If ``G`` is neither 2x1 nor 1x1.
    """
    Gss = as_ss(G, "G")
    gy = Gss[Gss.noutputs - 1, 0] if Gss.noutputs == 2 else Gss
    if (gy.noutputs, gy.ninputs) != (1, 1):
        raise ShapeError(f"G must be [Gz; Gy] (2x1) or Gy (1x1), got {Gss.noutputs}x{Gss.ninputs}")
    ts = _ts(timebase_of(gy))
    gs = control.series(weights.w1_ss(ts), gy)
    Mi = np.array([[0.0, 1.0, 1.0]])
    Mo_dyn = np.array([[1.0], [0.0], [-1.0]])
    Mo_dir = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 0.0]])
    return GeneralizedPlant(_wrap(gs, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=1)


def reference_block(weights: Weights, ts: float | None) -> control.StateSpace:
    """Return the reference path of the nine-block problems, ``r_z -> [t, r_m]``.

    ``r_m = beta1 W_r r_z`` is the reference the controller measures and ``t = Tr r_m`` the
    target of ``z`` (eq. 3.12 with ``V``; ``W_r = 1`` for the thesis criterion, the tracking
    criterion's weight otherwise, :mod:`inferctl.design.tracking`).

    Parameters
    ----------
    weights : Weights
        ``Tr``, ``beta1`` and the criterion.
    ts : float or None
        Sampling time (s) of the Tustin weights, or ``None`` (continuous).

    Returns
    -------
    control.StateSpace
        One input ``r_z``, outputs ``[t, r_m]``, states ``[x_Wr; x_Tr]``.
    """
    Aw, Bw, Cw, Dw = ss_data(weights.wr_ss(ts))
    At, Bt, Ct, Dt = ss_data(weights.tr_ss(ts))
    b1 = weights.beta1
    nw, nt = Aw.shape[0], At.shape[0]
    A = np.block([[Aw, np.zeros((nw, nt))], [Bt @ Cw, At]])
    B = b1 * np.vstack([Bw, Bt @ Dw])
    C = np.block([[Dt @ Cw, Ct], [Cw, np.zeros((1, nt))]])
    D = b1 * np.vstack([Dt @ Dw, Dw])
    return control.ss(A, B, C, D, ts if ts is not None else 0)


def tracking_kappa(weights: Weights, G: control.LTI) -> float:
    """``kappa`` of the ``y`` reference model: 0 for the thesis criterion, else ``Gy(0)/Gz(0)``.

    The spec's own ``kappa`` if set, otherwise :func:`inferctl.design.tracking.dc_ratio` of
    ``G`` (the unscaled ``[Gz; Gy]``).

    Parameters
    ----------
    weights : Weights
        The criterion.
    G : control.LTI
        ``[Gz; Gy]`` (2x1).

    Returns
    -------
    float
        ``kappa``.
    """
    if weights.tracking is None:
        return 0.0
    if weights.tracking.kappa is not None:
        return weights.tracking.kappa
    return dc_ratio(G)


def nine_block_plant(G: control.LTI, weights: Weights) -> GeneralizedPlant:
    """Nine-block inferential generalized plant (eq. 3.12, 4.20, weighted as in eq. 3.14).

    With ``weights.tracking`` set, the tracking criterion (:mod:`inferctl.design.tracking`):
    ``r_z`` enters through ``W_r`` and the ``y`` output is ``y - kappa Tr beta1 W_r r_z``.

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` (2x1), continuous or discrete.
    weights : Weights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2`` and the criterion.

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_z, r_y, r_u, u_s]`` (``V``-normalized), outputs
        ``[e_z, y, u, r_z, r_y - y]`` (``W``-weighted performance outputs), so that
        ``F_l(P, K_s) = W F_l(P_eq3.12(Gs), K_s) V``.

    Raises
    ------
    ShapeError
        If ``G`` is not 2x1.
    """
    Gss = _plant_blocks(G)
    ts = _ts(timebase_of(Gss))
    gs = control.series(weights.w1_ss(ts), Gss)
    kappa = tracking_kappa(weights, Gss)
    dyn = control.append(gs, reference_block(weights, ts))  # inputs [v, r_z], outputs [z_s, y_s, t, r_m]
    a, b2 = weights.alpha, weights.beta2
    Mi = np.array([[0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0]])
    Mo_dyn = np.array(
        [[b2 * a, 0.0, -b2 * a, 0.0], [0.0, 1.0, -kappa, 0.0], [0.0, 0.0, 0.0, 0.0],
         [0.0, 0.0, 0.0, 1.0], [0.0, -1.0, 0.0, 0.0]]
    )
    Mo_dir = np.array(
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0],
         [0.0, 1.0, 0.0, 0.0]]
    )
    return GeneralizedPlant(_wrap(dyn, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=2)


def synthesis_form(P: GeneralizedPlant, weights: Weights, kappa: float
                   ) -> tuple[GeneralizedPlant, control.StateSpace | None]:
    """Return the plant the nine-block synthesis runs on, and the map back to the standard controller.

    With the tracking criterion the measurements ``[r_m, r_y - y]`` of ``P`` are replaced by
    ``T [r_m, r_y - y]``, ``T`` = :func:`~inferctl.design.tracking.measurement_transform`
    (Tustin at the plant's rate), so that every controller of the synthesis tracks at DC
    exactly; a synthesized ``K_syn`` is ``K_syn T`` on ``P`` (same closed loop).  For the thesis
    criterion, ``P`` itself and ``None``.

    Parameters
    ----------
    P : GeneralizedPlant
        A nine-block plant (:func:`nine_block_plant` or the robust one); its last two outputs
        are the measurements.
    weights : Weights
        The criterion.
    kappa : float
        ``Gy(0)/Gz(0)`` of the design model.

    Returns
    -------
    (GeneralizedPlant, control.StateSpace or None)
        The synthesis plant and ``T`` (``None``: no transform).
    """
    if weights.tracking is None:
        return P, None
    ts = _ts(timebase_of(P.sys))
    T = measurement_transform(weights.tracking, kappa)
    T = T if ts is None else discretize(T, ts, prewarp_hz=weights.prewarp_hz)
    A, B, C, D = ss_data(P.sys)
    At, Bt, Ct, Dt = ss_data(T)
    n, nt, nz = A.shape[0], At.shape[0], P.sys.noutputs - 2
    # outputs [z; T y]: T's state is driven by P's measurements
    Aa = np.block([[A, np.zeros((n, nt))], [Bt @ C[nz:], At]])
    Ba = np.vstack([B, Bt @ D[nz:]])
    Ca = np.block([[C[:nz], np.zeros((nz, nt))], [Dt @ C[nz:], Ct]])
    Da = np.vstack([D[:nz], Dt @ D[nz:]])
    sys = control.ss(Aa, Ba, Ca, Da, P.sys.dt)
    return GeneralizedPlant(sys, n_u=P.n_u, n_y=P.n_y, w_groups=P.w_groups, z_groups=P.z_groups), T


def standard_controller(K_syn: control.StateSpace, T: control.StateSpace | None) -> control.StateSpace:
    """Return ``K_syn T``: a controller of :func:`synthesis_form` on the standard measurements.

    Parameters
    ----------
    K_syn : control.StateSpace
        Controller synthesized on the transformed plant (1x2).
    T : control.StateSpace or None
        The transform (``None``: returned unchanged).

    Returns
    -------
    control.StateSpace
        1x2 controller with inputs ``[r_z, e_y]``.
    """
    if T is None:
        return K_syn
    return control.series(T, K_syn)


# ---------------------------------------------------------------------- shaped <-> final controller
def final_controller(
    K_s: control.LTI, weights: Weights, timebase: TimeBase | None = None
) -> control.StateSpace:
    """Return the final controller ``K = W1 K_s`` (Sec. 4.5.1).

    Parameters
    ----------
    K_s : control.LTI
        Shaped controller (SISO or 1x2).
    weights : Weights
        Only ``W1`` enters.
    timebase : Continuous or Discrete, optional
        Time base of ``W1`` (default: that of ``K_s``).

    Returns
    -------
    control.StateSpace
        ``W1 K_s``.
    """
    Ks = as_ss(K_s, "K_s")
    tb = timebase if timebase is not None else timebase_of(Ks)
    return control.series(Ks, weights.w1_ss(_ts(tb)))


def shaped_controller(
    K: control.LTI, weights: Weights, *, rtol: float = 1e-6, n_check: int = 200
) -> control.StateSpace:
    """``K_s = W1^{-1} K`` (columns of a SISO or 1x2 controller), cancelling common factors.

    The product is formed as a transfer function, common poles and zeros are cancelled
    (``minreal``), and the result is checked against ``K / W1`` on a grid.  When that fails
    (a high-order ``K = W1 K_s``, e.g. a D-K controller in the loop of an iteration's
    experiments, issue 21), the modes of ``W1`` are cancelled in state space instead
    (:func:`inferctl.design.shaped_ss.strip_weight`) and checked the same way.  For synthesized
    controllers whose ``K_s`` is at hand, keep that one instead of calling this.

    Parameters
    ----------
    K : control.LTI
        Final controller, SISO or 1x2.
    weights : Weights
        ``W1``.
    rtol : float
        Relative tolerance of the grid check against ``K / W1``.
    n_check : int
        Number of grid points of the check.

    Returns
    -------
    control.StateSpace
        ``K_s``.

    Raises
    ------
    AssumptionError
        (``"proper weight"``) if ``W1^{-1} K`` is improper (``K`` rolls off less than ``W1``).
    ConvergenceError
        If the cancelled realization does not reproduce ``K / W1`` to ``rtol``.
    """
    tb = timebase_of(K)
    ts = _ts(tb)
    w1 = weights.w1_tf(ts)
    # check against K / W1 on a grid
    w = np.geomspace(2 * np.pi * 0.1, (tb.nyquist_rad_s * 0.9) if ts else 2 * np.pi * 1e4, n_check)
    w1_fr = FrequencyResponse.from_system(w1, w).data
    want = FrequencyResponse.from_system(K, w).data / w1_fr

    def error_of(Ks: control.StateSpace) -> float:
        got = FrequencyResponse.from_system(Ks, w).data
        return float(np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300)))

    improper: AssumptionError | None = None
    try:
        Ks = _shaped_tf(K, w1)
        err = error_of(Ks)
    except AssumptionError as exc:
        err, improper = np.inf, exc
    except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, OverflowError):
        err = np.inf  # polynomial coefficients of a high-order K overflow
    if err <= rtol:
        return Ks
    # a high-order K (a designed controller in the loop, issue 21): the cancellation in state
    # space (inferctl.design.shaped_ss); only when the transfer-function route failed
    Kss = control.ss(K)
    Ks_ss = strip_weight(Kss, weights.w1_ss(ts))
    if error_of(Ks_ss) <= rtol:
        return Ks_ss
    if improper is not None:
        raise improper
    raise ConvergenceError(
        f"W1^{{-1}} K via pole-zero cancellation deviates by {err:.3g} (relative) from K/W1; "
        "pass the shaped controller K_s explicitly"
    )


def _shaped_tf(K: control.LTI, w1: control.TransferFunction) -> control.StateSpace:
    """``W1^{-1} K`` column by column as transfer functions, common factors cancelled (``minreal``)."""
    Ktf = control.tf(K)
    cols = []
    for j in range(Ktf.ninputs):
        kj = Ktf[0, j]
        num = np.polymul(np.atleast_1d(kj.num[0][0]), np.atleast_1d(w1.den[0][0]))
        den = np.polymul(np.atleast_1d(kj.den[0][0]), np.atleast_1d(w1.num[0][0]))
        q = control.tf(num, den, Ktf.dt).minreal(tol=1e-7)
        if len(np.trim_zeros(q.num[0][0], "f")) > len(np.trim_zeros(q.den[0][0], "f")):
            raise AssumptionError(
                "proper weight", "W1^{-1} K is improper: K must roll off at least as fast as W1"
            )
        cols.append(control.ss(q))
    return cols[0] if len(cols) == 1 else _hstack_ss(cols[0], cols[1])


def _hstack_ss(a: control.StateSpace, b: control.StateSpace) -> control.StateSpace:
    Aa, Ba, Ca, Da = ss_data(a)
    Ab, Bb, Cb, Db = ss_data(b)
    n1, n2 = Aa.shape[0], Ab.shape[0]
    A = np.block([[Aa, np.zeros((n1, n2))], [np.zeros((n2, n1)), Ab]])
    B = np.block([[Ba, np.zeros((n1, 1))], [np.zeros((n2, 1)), Bb]])
    return control.ss(A, B, np.hstack([Ca, Cb]), np.hstack([Da, Db]), a.dt)


# ---------------------------------------------------------------------- the inferential loop
def inferential_loop(G: control.LTI, K: control.LTI) -> control.StateSpace:
    """Return the closed loop of ``G = [Gz; Gy]`` and ``K = [K1 K2]`` (or SISO ``K``), eq. (3.11).

    Inputs ``[r_z, r_y, r_u]``, outputs ``[z, y, u]`` with ``u = K1 r_z + K2 (r_y - y) + r_u``;
    the transfer matrix is ``[Gz; Gy; 1] S [K1 K2 1]``, ``S = (1 + K2 Gy)^{-1}``.

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` (2x1).
    K : control.LTI
        SISO or 1x2 controller.

    Returns
    -------
    control.StateSpace
        The closed loop, states ``[x_G; x_K]``.
    """
    Gss = _plant_blocks(G)
    Mi = np.array([[0.0, 0.0, 1.0, 1.0]])
    Mo_dyn = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, -1.0]])
    Mo_dir = np.array(
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0],
         [0.0, 1.0, 0.0, 0.0]]
    )
    P0 = GeneralizedPlant(_wrap(Gss, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=2)
    cl = lft_lower(P0, as_controller_12(K, Gss.dt))
    assert isinstance(cl, control.StateSpace)
    return cl


def inferential_loop_stability(G: control.LTI, K: control.LTI, *, tol: float = 1e-9) -> StabilityResult:
    """Check internal stability of the loop ``G = [Gz; Gy]``, ``K = [K1 K2]`` (Def. 3.1, Prop. 3.1).

    Tests the eigenvalues of the closed-loop state matrix of :func:`inferential_loop`
    (all states of ``G`` and ``K``, so hidden modes count too).  ``Tr`` and the weights are
    stable by construction and do not change the answer.  For a generalized plant use
    :func:`inferctl.lti.lft.internal_stability`.

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` (2x1).
    K : control.LTI
        SISO or 1x2 controller.
    tol : float
        Required stability margin.

    Returns
    -------
    StabilityResult
        Poles and verdict.
    """
    cl = inferential_loop(G, K)
    return stability_of_matrix(ss_data(cl)[0], timebase_of(cl), margin=tol)
