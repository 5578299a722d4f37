"""The two control problems: four-block (eq. 3.2, 3.4) and nine-block inferential (eq. 3.11-3.14).

Both are built on the *shaped* plant (eq. 4.18, 4.20) ``Gs = diag(alpha, 1) [Gz; Gy] W1``,
so that synthesis returns a shaped controller ``K_s`` and the final controller is
``K = W1 K_s`` (Sec. 4.5.1).  Signal orders (CONVENTIONS):

* four-block ``P4``: inputs ``[r_y, r_u, u_s]``, outputs ``[y, u, e]`` with ``e = r_y - y``
  (eq. 3.4 with ``Gy`` replaced by ``Gy W1``); ``F_l(P4, K_s) = [Gy W1; 1] S [K_s 1]``.
* nine-block ``P9``: inputs ``[r_z, r_y, r_u, u_s]``, outputs ``[e_z, y, u, r_z, r_y - y]``,
  i.e. eq. (3.12) with the measurements permuted to ``[r_z; r_y - y]`` so that
  ``K_s = [K_s1 K_s2]`` acts as in eq. (3.13); ``Tr`` multiplied by ``alpha`` (Sec. 4.5.2);
  ``W = diag(beta2, 1, 1)`` and ``V = diag(beta1, 1, 1)`` folded in, so
  ``F_l(P9, K_s) = W ([alpha Gz W1; Gy W1; 1] S [K_s1 K_s2 1] - diag(alpha Tr, 0, 0)) V``
  with ``S = (1 + K_2 Gy)^{-1}`` and ``K = W1 K_s``.

The criteria ``J4`` and ``J9`` (eq. 3.5, 3.14) are the H-infinity norms of these closed
loops, evaluated either in state space or per frequency on FRF data (eq. 3.13 evaluated
pointwise, ``K_s = K / W1`` pointwise).  Weights are discretized (Tustin, see
:mod:`inferctl.design.weights`) at the plant's sampling time when the plant is discrete.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.weights import Weights
from inferctl.errors import AssumptionError, ConvergenceError, DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.timebase import Discrete, TimeBase, same_timebase, timebase_of

__all__ = [
    "J4",
    "J9",
    "Criterion",
    "StabilityCheck",
    "closed_loop_rz",
    "final_controller",
    "four_block_plant",
    "inferential_loop",
    "internal_stability",
    "lft_lower_ss",
    "lft_stability",
    "nine_block_plant",
    "shaped_controller",
]


# ---------------------------------------------------------------------- helpers
def _ts(tb: TimeBase) -> float | None:
    return tb.ts_s if isinstance(tb, Discrete) else None


def _as_ss(sys: object, name: str, dt: float | None = None) -> control.StateSpace:
    if isinstance(sys, control.StateSpace):
        return sys
    if isinstance(sys, control.TransferFunction):
        return control.ss(sys)
    arr = np.atleast_2d(np.asarray(sys, dtype=float))
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a python-control system or a gain matrix, got {arr.shape}")
    return control.ss([], [], [], arr, dt if dt is not None else 0)


def _plant_blocks(G: control.LTI) -> control.StateSpace:
    G = _as_ss(G, "G")
    if G.ninputs != 1 or G.noutputs != 2:
        raise ShapeError(
            f"G must be the 2x1 plant [Gz; Gy] (input u, outputs z, y), got {G.noutputs}x{G.ninputs}"
        )
    return G


def _abcd(sys: control.StateSpace) -> tuple[NDArray, ...]:
    n = sys.nstates
    A = np.asarray(sys.A, dtype=float).reshape(n, n)
    B = np.asarray(sys.B, dtype=float).reshape(n, sys.ninputs)
    C = np.asarray(sys.C, dtype=float).reshape(sys.noutputs, n)
    D = np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs)
    return A, B, C, D


def _wrap(dyn: control.StateSpace, Mi: NDArray, Mo_dyn: NDArray, Mo_dir: NDArray) -> control.StateSpace:
    """``y = Mo_dyn dyn(Mi x) + Mo_dir x`` as one state-space system."""
    A, B, C, D = _abcd(dyn)
    return control.ss(A, B @ Mi, Mo_dyn @ C, Mo_dyn @ D @ Mi + Mo_dir, dyn.dt)


def _k12(K: control.LTI, dt: float | None) -> control.StateSpace:
    """Return the controller as 1x2 ``[K1 K2]``; a SISO ``K`` becomes ``[K K]`` (same states)."""
    Kss = _as_ss(K, "K", dt)
    if Kss.noutputs != 1 or Kss.ninputs not in (1, 2):
        raise ShapeError(f"K must be SISO or 1x2 [K1 K2], got {Kss.noutputs}x{Kss.ninputs}")
    if Kss.ninputs == 1:
        A, B, C, D = _abcd(Kss)
        Kss = control.ss(A, np.hstack([B, B]), C, np.hstack([D, D]), Kss.dt)
    return Kss


def lft_lower_ss(P: GeneralizedPlant, K: control.StateSpace) -> control.StateSpace:
    """Lower LFT ``F_l(P, K)`` in state space (``u = K y``), states ``[x_P; x_K]``.

    Raises
    ------
    ShapeError
        Mismatched sizes or time bases.
    DataError
        Ill-posed interconnection (``I - D22 D_K`` singular).
    """
    from inferctl.lti.lft import lft_lower

    K = _as_ss(K, "K", P.sys.dt)
    if (K.ninputs, K.noutputs) != (P.n_y, P.n_u):
        raise ShapeError(f"K must be {P.n_u}x{P.n_y} for this plant, got {K.noutputs}x{K.ninputs}")
    if K.nstates and not same_timebase(timebase_of(K), P.timebase):
        raise ShapeError(f"time bases differ: P {P.timebase}, K {timebase_of(K)}")
    if not K.nstates:  # a static gain: give it the plant's time base
        K = control.ss(np.zeros((0, 0)), np.zeros((0, P.n_y)), np.zeros((P.n_u, 0)),
                       np.asarray(K.D), P.sys.dt)
    return lft_lower(P, K)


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
    """
    Gss = _as_ss(G, "G")
    gy = Gss[Gss.noutputs - 1, 0] if Gss.noutputs == 2 else Gss
    if (gy.noutputs, gy.ninputs) != (1, 1):
        raise ShapeError(f"G must be [Gz; Gy] (2x1) or Gy (1x1), got {Gss.noutputs}x{Gss.ninputs}")
    ts = _ts(timebase_of(gy))
    gs = control.series(weights.w1_ss(ts), gy)
    Mi = np.array([[0.0, 1.0, 1.0]])
    Mo_dyn = np.array([[1.0], [0.0], [-1.0]])
    Mo_dir = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 0.0, 0.0]])
    return GeneralizedPlant(_wrap(gs, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=1)


def nine_block_plant(G: control.LTI, weights: Weights) -> GeneralizedPlant:
    """Nine-block inferential generalized plant (eq. 3.12, 4.20, weighted as in eq. 3.14).

    Parameters
    ----------
    G : control.StateSpace
        ``[Gz; Gy]`` (2x1), continuous or discrete.
    weights : Weights
        ``W1``, ``alpha``, ``Tr``, ``beta1``, ``beta2``.

    Returns
    -------
    GeneralizedPlant
        Inputs ``[r_z, r_y, r_u, u_s]`` (``V``-normalized), outputs
        ``[e_z, y, u, r_z, r_y - y]`` (``W``-weighted performance outputs), so that
        ``F_l(P, K_s) = W F_l(P_eq3.12(Gs), K_s) V``.
    """
    Gss = _plant_blocks(G)
    ts = _ts(timebase_of(Gss))
    gs = control.series(weights.w1_ss(ts), Gss)
    tr = weights.tr_ss(ts)
    dyn = control.append(gs, tr)  # inputs [v, r], outputs [z_s, y_s, t]
    a, b1, b2 = weights.alpha, weights.beta1, weights.beta2
    Mi = np.array([[0.0, 0.0, 1.0, 1.0], [b1, 0.0, 0.0, 0.0]])
    Mo_dyn = np.array(
        [[b2 * a, 0.0, -b2 * a], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
    )
    Mo_dir = np.array(
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [b1, 0.0, 0.0, 0.0],
         [0.0, 1.0, 0.0, 0.0]]
    )
    return GeneralizedPlant(_wrap(dyn, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=2)


# ---------------------------------------------------------------------- shaped <-> final controller
def final_controller(
    K_s: control.LTI, weights: Weights, timebase: TimeBase | None = None
) -> control.StateSpace:
    """``K = W1 K_s`` (Sec. 4.5.1), in the time base of ``K_s`` (or ``timebase``)."""
    Ks = _as_ss(K_s, "K_s")
    tb = timebase if timebase is not None else timebase_of(Ks)
    return control.series(Ks, weights.w1_ss(_ts(tb)))


def shaped_controller(
    K: control.LTI, weights: Weights, *, rtol: float = 1e-6, n_check: int = 200
) -> control.StateSpace:
    """``K_s = W1^{-1} K`` (columns of a SISO or 1x2 controller), cancelling common factors.

    The product is formed as a transfer function, common poles and zeros are cancelled
    (``minreal``), and the result is checked against ``K / W1`` on a grid.  Intended for
    low-order controllers such as ``K_exp``; for synthesized controllers keep the ``K_s``
    that synthesis returned instead of calling this.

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
    Ks = cols[0] if len(cols) == 1 else _hstack_ss(cols[0], cols[1])
    # check against K / W1 on a grid
    w = np.geomspace(2 * np.pi * 0.1, (tb.nyquist_rad_s * 0.9) if ts else 2 * np.pi * 1e4, n_check)
    pts = np.array([tb.point(x) for x in w])
    want = np.asarray(K(pts, squeeze=False)) / np.asarray(w1(pts)).reshape(1, 1, -1)
    got = np.asarray(Ks(pts, squeeze=False))
    err = np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300))
    if err > rtol:
        raise ConvergenceError(
            f"W1^{{-1}} K via pole-zero cancellation deviates by {err:.3g} (relative) from K/W1; "
            "pass the shaped controller K_s explicitly"
        )
    return Ks


def _hstack_ss(a: control.StateSpace, b: control.StateSpace) -> control.StateSpace:
    Aa, Ba, Ca, Da = _abcd(a)
    Ab, Bb, Cb, Db = _abcd(b)
    n1, n2 = Aa.shape[0], Ab.shape[0]
    A = np.block([[Aa, np.zeros((n1, n2))], [np.zeros((n2, n1)), Ab]])
    B = np.block([[Ba, np.zeros((n1, 1))], [np.zeros((n2, 1)), Bb]])
    return control.ss(A, B, np.hstack([Ca, Cb]), np.hstack([Da, Db]), a.dt)


def _ks_12(K: control.LTI | None, K_s: control.LTI | None, weights: Weights, dt: float) -> control.StateSpace:
    if K_s is None:
        if K is None:
            raise DataError("give K (final controller) or K_s (shaped controller)")
        K_s = shaped_controller(K, weights)
    return _k12(K_s, dt)


# ---------------------------------------------------------------------- closed loops
def inferential_loop(G: control.LTI, K: control.LTI) -> control.StateSpace:
    """Return the closed loop of ``G = [Gz; Gy]`` and ``K = [K1 K2]`` (or SISO ``K``), eq. (3.11).

    Inputs ``[r_z, r_y, r_u]``, outputs ``[z, y, u]`` with ``u = K1 r_z + K2 (r_y - y) + r_u``;
    the transfer matrix is ``[Gz; Gy; 1] S [K1 K2 1]``, ``S = (1 + K2 Gy)^{-1}``.
    States ``[x_G; x_K]``.
    """
    Gss = _plant_blocks(G)
    Mi = np.array([[0.0, 0.0, 1.0, 1.0]])
    Mo_dyn = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, -1.0]])
    Mo_dir = np.array(
        [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0],
         [0.0, 1.0, 0.0, 0.0]]
    )
    P0 = GeneralizedPlant(_wrap(Gss, Mi, Mo_dyn, Mo_dir), n_u=1, n_y=2)
    return lft_lower_ss(P0, _k12(K, Gss.dt))


def closed_loop_rz(
    G: control.LTI | FrequencyResponse, K: control.LTI | FrequencyResponse
) -> control.StateSpace | FrequencyResponse:
    """Closed-loop responses ``r_z -> [z; y]`` = ``[Gz; Gy] S K1`` (Fig. 4.10, 5.2).

    State space for a model ``G``; on ``G``'s grid for FRF data (``K`` as data on the same
    grid or a model evaluated there).  For a SISO ``K``, ``K1 = K2 = K``.
    """
    if isinstance(G, FrequencyResponse):
        gz, gy, k1, k2 = _frd_parts(G, K)
        s = 1.0 / (1.0 + k2 * gy)
        data = np.stack([gz * s * k1, gy * s * k1], axis=1)[:, :, None]
        return G.with_data(data, outputs=("z", "y"), inputs=("r_z",))
    cl = inferential_loop(G, K)
    return cl[[0, 1], 0]


# ---------------------------------------------------------------------- internal stability
@dataclass(frozen=True, eq=False)
class StabilityCheck:
    """Closed-loop poles and the stability margin (Def. 3.1, Prop. 3.1).

    Attributes
    ----------
    stable : bool
        All poles strictly inside the stability region (by more than ``tol``).
    poles : ndarray
        Closed-loop poles (rad/s in continuous time, ``z`` in discrete time).
    margin : float
        ``-max Re(p)`` (continuous, 1/s) or ``1 - max |p|`` (discrete); > 0 iff stable.
    worst_pole : complex
        The pole that sets the margin.
    timebase : Continuous or Discrete
    """

    stable: bool
    poles: NDArray[np.complex128]
    margin: float
    worst_pole: complex
    timebase: TimeBase


def _check_poles(A: NDArray, tb: TimeBase, tol: float) -> StabilityCheck:
    from inferctl.lti.ssops import stability_of_matrix

    st = stability_of_matrix(A, tb, margin=tol)
    p = st.poles
    if p.size == 0:
        return StabilityCheck(True, p, float("inf"), complex("nan"), tb)
    disc = isinstance(tb, Discrete)
    k = int(np.argmax(np.abs(p))) if disc else int(np.argmax(p.real))
    margin = 1.0 - st.spectral_radius if disc else -st.max_real_part
    return StabilityCheck(st.stable, p, margin, complex(p[k]), tb)


def internal_stability(G: control.LTI, K: control.LTI, *, tol: float = 1e-9) -> StabilityCheck:
    """Check internal stability of the loop ``G = [Gz; Gy]``, ``K = [K1 K2]`` (Def. 3.1, Prop. 3.1).

    Tests the eigenvalues of the closed-loop state matrix of :func:`inferential_loop`
    (all states of ``G`` and ``K``, so hidden modes count too).  ``Tr`` and the weights are
    stable by construction and do not change the answer.
    """
    cl = inferential_loop(G, K)
    return _check_poles(_abcd(cl)[0], timebase_of(cl), tol)


def lft_stability(P: GeneralizedPlant, K: control.LTI, *, tol: float = 1e-9) -> StabilityCheck:
    """Poles of ``F_l(P, K)`` (all states of ``P`` and ``K``), Prop. 3.1."""
    cl = lft_lower_ss(P, _as_ss(K, "K", P.sys.dt))
    return _check_poles(_abcd(cl)[0], P.timebase, tol)


# ---------------------------------------------------------------------- criteria
@dataclass(frozen=True, eq=False)
class Criterion:
    """Value of ``J = ||W F_l(P, K_s) V||_inf`` (eq. 3.5, 3.14).

    Attributes
    ----------
    value : float
        The H-infinity norm (``inf`` if the closed loop is unstable).
    peak_hz : float
        Frequency of the peak (Hz).
    freqs_hz : ndarray
        Grid on which ``sigma_max`` is given.
    sigma_max : ndarray
        Largest singular value of the weighted closed loop per frequency.
    method : str
        ``"frd"`` (per frequency, data), ``"frd-refined"`` (data from a model evaluated again
        on fine grids around the peaks), ``"hinf_norm"`` (state space, inferctl.lti.norms) or
        ``"unstable"``.
    stable : bool
        Internal stability of the closed loop (state-space evaluation only; ``True`` for data).
    """

    value: float
    peak_hz: float
    freqs_hz: NDArray[np.float64]
    sigma_max: NDArray[np.float64]
    method: str
    stable: bool = True


def _sigma(data: NDArray[np.complex128]) -> NDArray[np.float64]:
    return np.asarray(np.linalg.svd(data, compute_uv=False)[:, 0], dtype=float)


def _default_omega(tb: TimeBase) -> NDArray[np.float64]:
    hi = tb.nyquist_rad_s * (1 - 1e-9) if isinstance(tb, Discrete) else 2 * np.pi * 1e4
    return np.geomspace(2 * np.pi * 0.01, hi, 3000)


def _norm_ss(cl: control.StateSpace, omega: NDArray[np.float64]) -> tuple[float, float, str, NDArray]:
    """Exact H-infinity norm (Thm 3.1, :func:`inferctl.lti.norms.hinf_norm`) and sigma_max on a grid."""
    from inferctl.lti.norms import hinf_norm

    tb = timebase_of(cl)
    pts = np.array([tb.point(w) for w in omega])
    sig = _sigma(np.moveaxis(np.asarray(cl(pts, squeeze=False)), -1, 0))
    res = hinf_norm(cl)
    return float(res.value), float(res.peak_hz), "hinf_norm", sig


def _criterion_ss(cl: control.StateSpace, omega: NDArray | None) -> Criterion:
    tb = timebase_of(cl)
    om = _default_omega(tb) if omega is None else np.asarray(omega, dtype=float)
    st = _check_poles(_abcd(cl)[0], tb, 1e-9)
    if not st.stable:
        nan_sig = np.full(om.size, np.inf)
        return Criterion(float("inf"), float("nan"), om / (2 * np.pi), nan_sig, "unstable", False)
    val, pk, method, sig = _norm_ss(cl, om)
    return Criterion(val, pk, om / (2 * np.pi), sig, method, True)


def _frd_parts(G: FrequencyResponse, K: control.LTI | FrequencyResponse) -> tuple[NDArray, ...]:
    if G.shape != (2, 1):
        raise ShapeError(f"G must be the 2x1 FRF [Gz; Gy], got shape {G.shape}")
    gz, gy = G.data[:, 0, 0], G.data[:, 1, 0]
    if isinstance(K, FrequencyResponse):
        G.at_grid_of(K)
        kd = K.data
    else:
        pts = np.array([G.timebase.point(w) for w in G.omega_rad_s])
        kd = np.moveaxis(np.asarray(_as_ss(K, "K")(pts, squeeze=False)), -1, 0)
    if kd.shape[1] != 1 or kd.shape[2] not in (1, 2):
        raise ShapeError(f"K must be SISO or 1x2, got {kd.shape[1:]}")
    k1, k2 = (kd[:, 0, 0], kd[:, 0, 0]) if kd.shape[2] == 1 else (kd[:, 0, 0], kd[:, 0, 1])
    return gz, gy, k1, k2


def _frd_setup(G: FrequencyResponse, K: object, weights: Weights) -> tuple[NDArray, ...]:
    keep = G.omega_rad_s > 0
    if not np.all(keep):
        G = G.sel()
        G = FrequencyResponse(G.omega_rad_s[keep], G.data[keep], G.outputs, G.inputs, G.timebase)
        if isinstance(K, FrequencyResponse):
            K = FrequencyResponse(K.omega_rad_s[keep], K.data[keep], K.outputs, K.inputs, K.timebase)
    gz, gy, k1, k2 = _frd_parts(G, K)
    ts = _ts(G.timebase)
    w1 = weights.w1_freqresp(G.omega_rad_s, ts)
    tr = weights.tr_freqresp(G.omega_rad_s, ts)
    return G.omega_rad_s, gz, gy, k1, k2, w1, tr


def _criterion_from_data(om: NDArray, data: NDArray) -> Criterion:
    sig = _sigma(data)
    k = int(np.argmax(sig))
    return Criterion(float(sig[k]), float(om[k] / (2 * np.pi)), om / (2 * np.pi), sig, "frd", True)


def J4(
    G: control.LTI | FrequencyResponse,
    K: control.LTI | FrequencyResponse | None,
    weights: Weights,
    *,
    K_s: control.LTI | None = None,
    omega_rad_s: NDArray[np.float64] | None = None,
) -> Criterion:
    """Four-block criterion ``||F_l(P4, K_s)||_inf`` (eq. 3.2, 3.5) with ``K_s = W1^{-1} K``.

    Parameters
    ----------
    G : control.StateSpace or FrequencyResponse
        ``[Gz; Gy]`` (model: 2x1 or ``Gy`` alone; data: the 2x1 FRF, only ``Gy`` is used).
    K : control.LTI or FrequencyResponse or None
        Final SISO controller ``K = W1 K_s``.
    weights : Weights
    K_s : control.LTI, optional
        Shaped controller; avoids forming ``W1^{-1} K`` (state-space path only).
    omega_rad_s : ndarray, optional
        Grid for the reported ``sigma_max`` (state-space path).

    Returns
    -------
    Criterion
        On data: the per-frequency maximum singular value of
        ``[Gy W1; 1] S [K/W1  1]``, ``S = 1/(1 + K Gy)`` (frequency 0 excluded).
    """
    if isinstance(G, FrequencyResponse):
        if K is None:
            raise DataError("J4 on data needs the final controller K")
        om, _gz, gy, k1, _k2, w1, _tr = _frd_setup(G, K, weights)
        s = 1.0 / (1.0 + k1 * gy)
        ks = k1 / w1
        data = np.empty((om.size, 2, 2), dtype=complex)
        data[:, 0, 0] = gy * w1 * s * ks
        data[:, 0, 1] = gy * w1 * s
        data[:, 1, 0] = s * ks
        data[:, 1, 1] = s
        return _criterion_from_data(om, data)
    P = four_block_plant(G, weights)
    Ks = _as_ss(K_s, "K_s", P.sys.dt) if K_s is not None else shaped_controller(K, weights)
    if Ks.ninputs != 1:
        raise ShapeError("the four-block problem needs a SISO controller")
    return _criterion_ss(lft_lower_ss(P, Ks), omega_rad_s)


def J9(
    G: control.LTI | FrequencyResponse,
    K: control.LTI | FrequencyResponse | None,
    weights: Weights,
    *,
    K_s: control.LTI | None = None,
    omega_rad_s: NDArray[np.float64] | None = None,
) -> Criterion:
    """Nine-block inferential criterion ``||W F_l(P9, K_s) V||_inf`` (eq. 3.13, 3.14).

    ``K`` (final, ``K = W1 K_s``) may be SISO (``K1 = K2 = K``) or 1x2 ``[K1 K2]`` with inputs
    ``[r_z, e_y]``.  On data (``G`` a 2x1 FRF, ``K`` data on the same grid or a model), the
    per-frequency formula (3.13) on the shaped plant (4.20) is used::

        W ( [alpha Gz W1; Gy W1; 1] S [K1/W1  K2/W1  1] - diag(alpha Tr, 0, 0) ) V,
        S = 1/(1 + K2 Gy).

    See :func:`J4` for the other parameters.
    """
    if isinstance(G, FrequencyResponse):
        if K is None:
            raise DataError("J9 on data needs the final controller K")
        om, gz, gy, k1, k2, w1, tr = _frd_setup(G, K, weights)
        a = weights.alpha
        s = 1.0 / (1.0 + k2 * gy)
        left = np.stack([a * gz * w1, gy * w1, np.ones_like(gy)], axis=1)  # (n, 3)
        right = np.stack([k1 / w1, k2 / w1, np.ones_like(gy)], axis=1)
        data = left[:, :, None] * (s[:, None, None] * right[:, None, :])
        data[:, 0, 0] -= a * tr
        data = weights.W_matrix()[None] @ data @ weights.V_matrix()[None]
        return _criterion_from_data(om, data)
    P = nine_block_plant(G, weights)
    Ks = _ks_12(K, K_s, weights, P.sys.dt)
    return _criterion_ss(lft_lower_ss(P, Ks), omega_rad_s)
