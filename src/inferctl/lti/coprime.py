r"""Coprime factorizations: normalized right/left, and left with a co-inner numerator.

Definitions (thesis Sec. 4.1): ``{M~, N~}`` is a left coprime factorization (LCF) of ``G``
if ``M~`` is square and invertible, ``G = M~^{-1} N~`` and there are stable ``U, V`` with
the Bezout identity ``M~ V + N~ U = I`` (Def. 4.1, 4.2, eq. (4.1)); a right coprime
factorization (RCF) ``G = N M^{-1}`` has ``V M + U N = I``.  A stable ``X`` is co-inner if
``X X~ = I`` on the imaginary axis / unit circle (Def. 4.3); inner if ``X~ X = I``.

One Riccati core for everything
-------------------------------
For ``H = [A, B; C, D]`` (continuous or discrete) and a left factorization with output
injection ``L`` and a constant output scaling ``Z``::

    M = Z [A + L C | L      ; C | I]      N = Z [A + L C | B + L D ; C | D]      (1)

one has ``M^{-1} N = H`` for every ``L`` (Zhou-Doyle-Glover, Thm 5.9), and both are stable
iff ``A + L C`` is.  ``N`` is co-inner iff (dual of the inner lemma, ZDG Lemma 13.29 /
Cor. 21.? for discrete time) its controllability Gramian ``Y`` satisfies ``B~ D~^T + Y C~^T = 0``
and ``D~ D~^T + (C~ Y C~^T) = I`` with ``A~ = A + L C``, ``B~ = B + L D``, ``C~ = Z C``,
``D~ = Z D``.  Eliminating ``L`` gives exactly the *Kalman-filter* Riccati equation of
``x' = A x + B w, y = C x + D w`` (noise of unit intensity entering through ``[B; D]``):

continuous (``R = D D^T > 0``)::

    A Y + Y A^T - (Y C^T + B D^T) R^{-1} (C Y + D B^T) + B B^T = 0
    L = -(Y C^T + B D^T) R^{-1},   Z = R^{-1/2}                                   (2)

discrete (``H~ = D D^T + C Y C^T > 0``)::

    Y = A Y A^T - (A Y C^T + B D^T) H~^{-1} (C Y A^T + D B^T) + B B^T
    L = -(A Y C^T + B D^T) H~^{-1},  Z = H~^{-1/2}                               (3)

with ``Y`` the stabilizing solution.  This is the spectral factorization
``N N~ = I  <=>  M~ M = (H H~)^{-1}`` (``M^{-1} M^{-~} = H H~``) done in state space.

* :func:`coinner_lcf` applies (2)/(3) to ``H`` itself (thesis Sec. 4.3: ``H = [K1 V3, K2 V2, V1]``).
* :func:`normalized_lcf` applies it to ``[G, I]`` (realization ``[A, [B 0]; C, [D I]]``):
  then ``N_aug = [N~, M~]`` is co-inner, i.e. ``N~ N~^~ + M~ M~^~ = I`` (normalized LCF,
  McFarlane-Glover; ZDG Thm 13.37), with ``R = I + D D^T``.
* :func:`normalized_rcf` is the transpose: ``G^T = M~_t^{-1} N~_t``  ->  ``G = N M^{-1}`` with
  ``N = N~_t^T``, ``M = M~_t^T`` and ``F = L_t^T`` (the LQR gain of ``||C x + D u||^2 + ||u||^2``).

Bezout partners (ZDG Thm 5.9, "double coprime factorization"): with ``F`` such that
``A + B F`` is stable, ``V = [A + B F | -L Z^{-1}; C + D F | Z^{-1}]`` and
``U = [A + B F | L Z^{-1}; F | 0]`` satisfy ``M V + N U = I`` for the factors (1).
Imaginary-axis / unit-circle poles of ``H`` (integrators) are allowed: the Riccati equations
only need ``(C, A)`` detectable and the system matrix ``[A - lambda I, B; C, D]`` of full row
rank on the stability boundary.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import AssumptionError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import (
    as_statespace,
    eval_points,
    freqresp_matrices,
    make_ss,
    minimal_realization,
    ss_data,
    stability_of_matrix,
    sym_sqrt,
)
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, timebase_of

Array = NDArray[np.float64]


# ---------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class CoprimeResponse:
    """Factors of a coprime factorization evaluated on a grid (``U``, ``V`` if available)."""

    N: FrequencyResponse
    M: FrequencyResponse
    U: FrequencyResponse | None = None
    V: FrequencyResponse | None = None


@dataclass(frozen=True, eq=False)
class LeftCoprime:
    """Left coprime factorization ``G = M^{-1} N`` (thesis Def. 4.2), ``M V + N U = I`` (4.1).

    Attributes
    ----------
    N, M : control.StateSpace
        Stable numerator (``p x m``) and denominator (``p x p``), same time base as ``G``.
    U, V : control.StateSpace or None
        Stable Bezout partners (``m x p`` and ``p x p``) with ``M V + N U = I``.
    L : ndarray
        Output injection: the state matrix of ``N`` and ``M`` is ``A + L C``.
    Y : ndarray
        Stabilizing solution of the filter Riccati equation (2)/(3) of the module notes.
    Z : ndarray
        Output scaling of (1).
    F : ndarray or None
        State feedback used for the Bezout partners (``A + B F`` stable).
    kind : str
        ``"normalized"`` (``N N~ + M M~ = I``) or ``"coinner"`` (``N N~ = I``).
    """

    N: control.StateSpace
    M: control.StateSpace
    U: control.StateSpace | None
    V: control.StateSpace | None
    L: Array
    Y: Array
    Z: Array
    F: Array | None
    kind: str

    @property
    def timebase(self) -> TimeBase:
        """Time base of the factors."""
        return timebase_of(self.N)

    def response(self, omega_rad_s: ArrayLike) -> CoprimeResponse:
        """Evaluate ``N, M`` (and ``U, V``) on a grid in rad/s (vectorized)."""
        return _responses(self, omega_rad_s)


@dataclass(frozen=True, eq=False)
class RightCoprime:
    """Right coprime factorization ``G = N M^{-1}`` (thesis Def. 4.2), ``V M + U N = I``.

    Attributes
    ----------
    N, M : control.StateSpace
        Stable numerator (``p x m``) and denominator (``m x m``).
    U, V : control.StateSpace or None
        Stable Bezout partners (``m x p`` and ``m x m``) with ``V M + U N = I``.
    F : ndarray
        State feedback: the state matrix of ``N`` and ``M`` is ``A + B F``.
    X : ndarray
        Stabilizing solution of the control Riccati equation (the transpose of (2)/(3)).
    L : ndarray or None
        Output injection used for the Bezout partners.
    kind : str
        ``"normalized"`` (``N~ N + M~ M = I``).
    """

    N: control.StateSpace
    M: control.StateSpace
    U: control.StateSpace | None
    V: control.StateSpace | None
    F: Array
    X: Array
    L: Array | None
    kind: str

    @property
    def timebase(self) -> TimeBase:
        """Time base of the factors."""
        return timebase_of(self.N)

    def response(self, omega_rad_s: ArrayLike) -> CoprimeResponse:
        """Evaluate ``N, M`` (and ``U, V``) on a grid in rad/s (vectorized)."""
        return _responses(self, omega_rad_s)


def _responses(fact: LeftCoprime | RightCoprime, omega_rad_s: ArrayLike) -> CoprimeResponse:
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    tb = fact.timebase
    pts = eval_points(tb, w)

    def ev(sys: control.StateSpace | None) -> FrequencyResponse | None:
        if sys is None:
            return None
        return FrequencyResponse(w, freqresp_matrices(*ss_data(sys), pts), timebase=tb)

    N, M = cast(FrequencyResponse, ev(fact.N)), cast(FrequencyResponse, ev(fact.M))
    return CoprimeResponse(N, M, ev(fact.U), ev(fact.V))


# ---------------------------------------------------------------------------- Riccati core
def _pbh_diagnose(
    A: Array, Bw: Array, C: Array, tb: TimeBase, *, dual: bool
) -> AssumptionError | None:
    """Name the violated PBH condition on the closed unstable region, if any.

    For the filter equation of ``(A, Bw, C)`` a mode unobservable from ``C`` violates
    detectability and a boundary mode not excited by ``Bw`` leaves no stabilizing solution;
    ``dual=True`` means the data are the transposed (state-feedback) problem, so the labels swap.
    """
    n = A.shape[0]
    lam = np.linalg.eigvals(A) if n else np.zeros(0)
    bad = np.abs(lam) >= 1 - 1e-9 if isinstance(tb, Discrete) else lam.real >= -1e-9
    tol = 1e-9 * max(1.0, float(np.linalg.norm(A)) if n else 1.0)
    obs, exc = ("stabilizable", "detectable") if dual else ("detectable", "stabilizable")
    for lk in lam[bad]:
        if np.linalg.svd(np.vstack([A - lk * np.eye(n), C]), compute_uv=False)[-1] < tol:
            return AssumptionError(
                obs,
                f"mode at {lk:.6g} is hidden ({obs} fails); no stable coprime factorization "
                "with this realization exists (remove hidden modes, e.g. with "
                "minimal_realization)",
            )
        if np.linalg.svd(np.hstack([A - lk * np.eye(n), Bw]), compute_uv=False)[-1] < tol:
            return AssumptionError(
                exc,
                f"mode at {lk:.6g} is hidden ({exc} fails); no stable coprime factorization "
                "with this realization exists (remove hidden modes, e.g. with "
                "minimal_realization)",
            )
    return None


def _are_with_retries(A: Array, C: Array, Q: Array, R: Array, S: Array, tb: TimeBase) -> Array:
    """Solve the filter ARE with scipy, retrying without balancing.

    scipy's balancing of the symplectic pencil can make the ordered QZ fail on companion-form
    realizations (seen on the shaped experimental controller W1^{-1} K_exp: "Reordering of
    (A, B) failed ... very ill-conditioned") although the unbalanced pencil is solved to full
    accuracy; the second attempt uses ``balanced=False``.  Bounded: two attempts.
    """
    solve = scipy.linalg.solve_discrete_are if isinstance(tb, Discrete) else scipy.linalg.solve_continuous_are
    try:
        return solve(A.T, C.T, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        return solve(A.T, C.T, Q, R, s=S, balanced=False)


def _filter_riccati(
    A: Array, Bw: Array, C: Array, Dw: Array, tb: TimeBase, *, dual: bool = False
) -> tuple[Array, Array, Array]:
    """Solve the filter ARE (2)/(3) of the module notes; return ``(Y, L, Z)``.

    Noise ``w`` enters as ``x' = A x + Bw w``, ``y = C x + Dw w``.  The result makes
    ``Z [A + L C | Bw + L Dw; C | Dw]`` co-inner and ``A + L C`` stable.
    """
    n, p = A.shape[0], C.shape[0]
    R = Dw @ Dw.T
    S = Bw @ Dw.T
    Q = Bw @ Bw.T
    if n == 0:
        _, Z = sym_sqrt_or_raise(R)
        return np.zeros((0, 0)), np.zeros((0, p)), Z
    if isinstance(tb, Continuous) and np.linalg.matrix_rank(R) < p:
        raise AssumptionError(
            "rank D",
            f"the feedthrough D ({Dw.shape[0]}x{Dw.shape[1]}) must have full row rank {p} for a "
            "proper co-inner factor in continuous time (rank "
            f"{np.linalg.matrix_rank(R)}); add a direct term (e.g. the V1 = I channel)",
        )
    try:
        Y = _are_with_retries(A, C, Q, R, S, tb)
    except (np.linalg.LinAlgError, ValueError) as exc:
        diag = _pbh_diagnose(A, Bw, C, tb, dual=dual)
        if diag is not None:
            raise diag from exc
        raise AssumptionError(
            "imaginary-axis zeros",
            "the Riccati equation has no stabilizing solution: the system matrix "
            "[A - lambda I, B; C, D] loses row rank on the stability boundary "
            f"(scipy: {exc})",
        ) from exc
    Y = 0.5 * (Y + Y.T)
    L = _gain(A, C, R, S, Y, tb)
    if stability_of_matrix(A + L @ C, tb, margin=0.0).stable:
        Y, L = _refine(A, Bw, C, Dw, Y, L, tb)
    Ht = R + C @ Y @ C.T if isinstance(tb, Discrete) else R
    _, Z = sym_sqrt_or_raise(Ht)
    st = stability_of_matrix(A + L @ C, tb, margin=0.0)
    if not st.stable:
        diag = _pbh_diagnose(A, Bw, C, tb, dual=dual)
        if diag is not None:
            raise diag
        raise AssumptionError(
            "imaginary-axis zeros",
            "Riccati solution is not stabilizing (A + L C has poles at max real part "
            f"{st.max_real_part:.3g}, spectral radius {st.spectral_radius:.3g}): the system matrix "
            "loses row rank on the stability boundary",
        )
    return Y, L, Z


def _gain(A: Array, C: Array, R: Array, S: Array, Y: Array, tb: TimeBase) -> Array:
    """Filter gain ``L`` of (2)/(3) for a given ``Y``."""
    if isinstance(tb, Discrete):
        Ht = R + C @ Y @ C.T
        return np.asarray(-np.linalg.solve(Ht.T, (A @ Y @ C.T + S).T).T, dtype=float)
    return np.asarray(-np.linalg.solve(R.T, (Y @ C.T + S).T).T, dtype=float)


def _are_residual(A: Array, Bw: Array, C: Array, Dw: Array, Y: Array, tb: TimeBase) -> float:
    """Relative residual of the filter ARE (2)/(3) at ``Y``."""
    L = _gain(A, C, Dw @ Dw.T, Bw @ Dw.T, Y, tb)
    Al, Bl = A + L @ C, Bw + L @ Dw
    res = Al @ Y @ Al.T - Y if isinstance(tb, Discrete) else Al @ Y + Y @ Al.T
    res = res + Bl @ Bl.T
    return float(np.linalg.norm(res) / max(1.0, float(np.linalg.norm(Y))))


def _refine(
    A: Array, Bw: Array, C: Array, Dw: Array, Y: Array, L: Array, tb: TimeBase, max_iter: int = 3
) -> tuple[Array, Array]:
    """Newton (Kleinman / Hewer) refinement of a stabilizing ARE solution.

    Each step solves the Lyapunov equation of the Gramian of ``[A + L C | Bw + L Dw]``
    (the co-inner condition of the module notes) and recomputes ``L``; a step is kept only
    if it lowers the ARE residual and keeps ``A + L C`` stable.
    """
    R, S = Dw @ Dw.T, Bw @ Dw.T
    best = _are_residual(A, Bw, C, Dw, Y, tb)
    for _ in range(max_iter):
        Al, Bl = A + L @ C, Bw + L @ Dw
        if isinstance(tb, Discrete):
            Yn = scipy.linalg.solve_discrete_lyapunov(Al, Bl @ Bl.T)
        else:
            Yn = scipy.linalg.solve_continuous_lyapunov(Al, -Bl @ Bl.T)
        Yn = 0.5 * (Yn + Yn.T)
        Ln = _gain(A, C, R, S, Yn, tb)
        rn = _are_residual(A, Bw, C, Dw, Yn, tb)
        if not (rn < best and stability_of_matrix(A + Ln @ C, tb, margin=0.0).stable):
            break
        Y, L, best = Yn, Ln, rn
    return Y, L


def sym_sqrt_or_raise(X: Array) -> tuple[Array, Array]:
    """Return ``(X^{1/2}, X^{-1/2})``; raise ``AssumptionError("rank D")`` if ``X`` is singular."""
    try:
        return sym_sqrt(X)
    except AssumptionError as exc:
        raise AssumptionError(
            "rank D",
            f"D D^T (+ C Y C^T) is singular (eigenvalues {np.linalg.eigvalsh(X)}); the row of "
            "transfer functions has no co-inner numerator with a proper denominator",
        ) from exc


def _state_feedback(A: Array, B: Array, C: Array, D: Array, tb: TimeBase) -> Array:
    """LQR gain ``F`` of ``||C x + D u||^2 + ||u||^2`` (``A + B F`` stable), via the dual filter ARE."""
    m = B.shape[1]
    Cz = np.vstack([C, np.zeros((m, A.shape[0]))])
    Dz = np.vstack([D, np.eye(m)])
    _, Lt, _ = _filter_riccati(A.T, Cz.T, B.T, Dz.T, tb, dual=True)
    return Lt.T


def _left_factors(
    A: Array, B: Array, C: Array, D: Array, L: Array, Z: Array, F: Array | None, tb: TimeBase
) -> tuple[control.StateSpace, ...]:
    """Factors (1) of the module notes and, if ``F`` is given, the Bezout partners."""
    p = C.shape[0]
    Al = A + L @ C
    M = make_ss(Al, L, Z @ C, Z, tb)
    N = make_ss(Al, B + L @ D, Z @ C, Z @ D, tb)
    if F is None:
        return N, M, None, None
    Zi = np.linalg.inv(Z)
    Af = A + B @ F
    V = make_ss(Af, -L @ Zi, C + D @ F, Zi, tb)
    U = make_ss(Af, L @ Zi, F, np.zeros((B.shape[1], p)), tb)
    return N, M, U, V


def _transpose(sys: control.StateSpace | None) -> control.StateSpace | None:
    if sys is None:
        return None
    A, B, C, D = ss_data(sys)
    return make_ss(A.T, C.T, B.T, D.T, timebase_of(sys))


# ---------------------------------------------------------------------------- public factorizations
def coinner_lcf(H: object, *, bezout: bool = False, minimal: bool = False) -> LeftCoprime:
    r"""Compute a left coprime factorization ``H = M^{-1} N`` with a co-inner numerator (thesis Def. 4.3).

    Used for the row ``H = [K1 V3, K2 V2, V1]`` of the experimental controller scaled by the
    weights (thesis Sec. 4.3, eq. (4.6)-(4.8)), so that ``N`` drops out of the criterion
    (4.7).  ``N N~ = I`` on the imaginary axis / unit circle; ``M`` is stable with stable
    inverse zeros at the poles of ``H``, but not normalized.  Implemented by the filter
    Riccati equation (2) (continuous) or (3) (discrete) of the module notes, i.e. a state-space
    spectral factorization ``M~ M = (H H~)^{-1}``.

    Parameters
    ----------
    H : control.StateSpace or control.TransferFunction
        ``p x m`` system with ``p <= m`` (stable or not; integrators allowed), continuous or
        discrete.  In continuous time its feedthrough must have full row rank.
    bezout : bool
        Also compute ``U, V`` with ``M V + N U = I`` (Def. 4.1).
    minimal : bool
        First remove uncontrollable/unobservable states (e.g. when ``H`` was assembled by
        stacking copies of the same controller).

    Returns
    -------
    LeftCoprime
        ``kind="coinner"``.

    Raises
    ------
    AssumptionError
        ``"rank D"`` (continuous ``D`` not of full row rank), ``"stabilizable"`` /
        ``"detectable"`` (a hidden unstable mode), ``"imaginary-axis zeros"`` (``H H~`` loses
        rank on the stability boundary).
    """
    ss = as_statespace(H, "H")
    if minimal:
        ss = minimal_realization(ss)
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    if C.shape[0] > B.shape[1]:
        raise ShapeError(
            f"a co-inner numerator needs p <= m; H is {C.shape[0]}x{B.shape[1]} (outputs x inputs)"
        )
    Y, L, Z = _filter_riccati(A, B, C, D, tb)
    F = _state_feedback(A, B, C, D, tb) if bezout else None
    N, M, U, V = _left_factors(A, B, C, D, L, Z, F, tb)
    return LeftCoprime(N, M, U, V, L, Y, Z, F, "coinner")


def normalized_lcf(G: object, *, bezout: bool = False) -> LeftCoprime:
    r"""Compute the normalized left coprime factorization ``G = M~^{-1} N~``, ``N~ N~^~ + M~ M~^~ = I``.

    McFarlane-Glover / Zhou-Doyle-Glover Thm 13.37 (continuous) and its discrete-time
    counterpart: the filter Riccati equation (2)/(3) of the module notes applied to ``[G, I]``,
    i.e. ``R~ = I + D D^T``, so that ``[N~ M~]`` is co-inner.  These are the factors of thesis
    eq. (3.6) (there written ``{N~, D~}``).

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Continuous or discrete; poles on the imaginary axis / unit circle allowed, but the
        realization must be stabilizable and detectable.
    bezout : bool
        Also compute ``U, V`` with ``M~ V + N~ U = I`` (Def. 4.1).

    Returns
    -------
    LeftCoprime
        ``kind="normalized"``.
    """
    ss = as_statespace(G, "G")
    A, B, C, D = ss_data(ss)
    tb = timebase_of(ss)
    p = C.shape[0]
    Bw = np.hstack([B, np.zeros((A.shape[0], p))])
    Dw = np.hstack([D, np.eye(p)])
    Y, L, Z = _filter_riccati(A, Bw, C, Dw, tb)
    F = _state_feedback(A, B, C, D, tb) if bezout else None
    N, M, U, V = _left_factors(A, B, C, D, L, Z, F, tb)
    return LeftCoprime(N, M, U, V, L, Y, Z, F, "normalized")


def normalized_rcf(G: object, *, bezout: bool = False) -> RightCoprime:
    r"""Compute the normalized right coprime factorization ``G = N M^{-1}``, ``N~ N + M~ M = I``.

    Zhou-Doyle-Glover Thm 13.37: ``M = [A + B F | B R^{-1/2}; F | R^{-1/2}]``,
    ``N = [A + B F | B R^{-1/2}; C + D F | D R^{-1/2}]`` with ``R = I + D^T D`` and ``F`` from
    the control Riccati equation (in discrete time ``R`` becomes ``I + D^T D + B^T X B``).
    Computed as the transpose of :func:`normalized_lcf` of ``G^T``.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Continuous or discrete; poles on the stability boundary allowed.
    bezout : bool
        Also compute ``U, V`` with ``V M + U N = I`` (Def. 4.1).

    Returns
    -------
    RightCoprime
        ``kind="normalized"``.
    """
    ss = as_statespace(G, "G")
    try:
        left = normalized_lcf(_transpose(ss), bezout=bezout)
    except AssumptionError as exc:  # the transpose swaps controllability and observability
        swap = {"stabilizable": "detectable", "detectable": "stabilizable"}
        if exc.condition not in swap:
            raise
        cond = swap[exc.condition]
        msg = str(exc).split("] ", 1)[-1].replace(f"({exc.condition} fails)", f"({cond} fails)")
        raise AssumptionError(cond, msg) from exc
    N, M = (
        cast(control.StateSpace, _transpose(left.N)),
        cast(control.StateSpace, _transpose(left.M)),
    )
    return RightCoprime(
        N,
        M,
        _transpose(left.U),
        _transpose(left.V),
        left.L.T,
        left.Y,
        None if left.F is None else left.F.T,
        "normalized",
    )


# ---------------------------------------------------------------------------- checks
@dataclass(frozen=True)
class GridCheck:
    """Maximum deviation of an identity over a frequency grid.

    Attributes
    ----------
    max_deviation : float
        ``max_k ||E(omega_k)||_2`` of the residual ``E``.
    at_freq_hz : float
        Frequency (Hz) where it occurs.
    tol : float
        Tolerance used for :attr:`ok`.
    ok : bool
        ``max_deviation <= tol``.
    """

    max_deviation: float
    at_freq_hz: float
    tol: float
    ok: bool

    def __bool__(self) -> bool:
        return self.ok


def _as_frd(X: object, omega_rad_s: ArrayLike | None) -> FrequencyResponse:
    if isinstance(X, FrequencyResponse):
        return X
    if omega_rad_s is None:
        raise ShapeError("give omega_rad_s to evaluate a state-space system")
    ss = as_statespace(X, "X")
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    tb = timebase_of(ss)
    return FrequencyResponse(w, freqresp_matrices(*ss_data(ss), eval_points(tb, w)), timebase=tb)


def _grid_check(E: NDArray[np.complex128], omega: Array, tol: float) -> GridCheck:
    s = np.linalg.svd(E, compute_uv=False)[:, 0] if E.size else np.zeros(len(omega))
    k = int(np.argmax(s)) if s.size else 0
    dev = float(s[k]) if s.size else 0.0
    return GridCheck(dev, float(omega[k] / (2 * np.pi)) if s.size else 0.0, tol, dev <= tol)


def is_inner(X: object, omega_rad_s: ArrayLike | None = None, *, tol: float = 1e-8) -> GridCheck:
    """Check ``X~ X = I`` on a grid (``X`` tall or square; ``X`` a system or a response)."""
    F = _as_frd(X, omega_rad_s)
    d = F.data
    E = np.conj(np.swapaxes(d, 1, 2)) @ d - np.eye(d.shape[2])
    return _grid_check(E, F.omega_rad_s, tol)


def is_coinner(X: object, omega_rad_s: ArrayLike | None = None, *, tol: float = 1e-8) -> GridCheck:
    """Check ``X X~ = I`` on a grid (thesis Def. 4.3; ``X`` wide or square)."""
    F = _as_frd(X, omega_rad_s)
    d = F.data
    E = d @ np.conj(np.swapaxes(d, 1, 2)) - np.eye(d.shape[1])
    return _grid_check(E, F.omega_rad_s, tol)


def bezout_residual(
    fact: LeftCoprime | RightCoprime, omega_rad_s: ArrayLike, *, tol: float = 1e-8
) -> GridCheck:
    """Residual of the Bezout identity on a grid (thesis Def. 4.1, eq. (4.1)).

    Left: ``M V + N U - I``; right: ``V M + U N - I``.

    Raises
    ------
    ShapeError
        If the factorization was computed without ``bezout=True``.
    """
    if fact.U is None or fact.V is None:
        raise ShapeError("factorization has no Bezout partners; compute it with bezout=True")
    r = fact.response(omega_rad_s)
    U, V = cast(FrequencyResponse, r.U).data, cast(FrequencyResponse, r.V).data
    E = (
        r.M.data @ V + r.N.data @ U
        if isinstance(fact, LeftCoprime)
        else V @ r.M.data + U @ r.N.data
    )
    E = E - np.eye(E.shape[1])
    return _grid_check(E, r.N.omega_rad_s, tol)


def factorization_residual(
    fact: LeftCoprime | RightCoprime,
    G: object,
    omega_rad_s: ArrayLike,
    *,
    tol: float = 1e-8,
    relative: bool = True,
) -> GridCheck:
    """Residual ``M^{-1} N - G`` (left) or ``N M^{-1} - G`` (right) on a grid (Def. 4.2 item 2).

    With ``relative`` the residual at each frequency is divided by ``max(1, sigma_max(G))``
    (large gains near an integrator otherwise dominate).  The grid must avoid the poles of
    ``G`` (e.g. 0 rad/s for an integrator).
    """
    r = fact.response(omega_rad_s)
    g = _as_frd(G, omega_rad_s).data
    if isinstance(fact, LeftCoprime):
        E = np.linalg.solve(r.M.data, r.N.data) - g
    else:
        Mt, Nt = np.swapaxes(r.M.data, 1, 2), np.swapaxes(r.N.data, 1, 2)
        E = np.swapaxes(np.linalg.solve(Mt, Nt), 1, 2) - g
    if relative and g.size:
        scale = np.maximum(1.0, np.linalg.svd(g, compute_uv=False)[:, 0])
        E = E / scale[:, None, None]
    return _grid_check(E, r.N.omega_rad_s, tol)
