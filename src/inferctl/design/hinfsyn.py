"""H-infinity suboptimal synthesis with gamma bisection (thesis App. A, Thm A.1).

The engine implements the general-plant formulas of Glover & Doyle (1988) in the form of
Zhou, Doyle & Glover (1996), Thm 17.1, which the thesis states as eq. (A.3)-(A.22) (after
McFarlane & Glover 1990, Thm 3.14).  The textbook assumptions are *normalized away* first:

1. ``D22 != 0``: loop shifting (Safonov, Limebeer & Chiang 1989): synthesize for ``D22 = 0``,
   then ``K = K0 (I + D22 K0)^{-1}``.
2. ``D12``, ``D21``: rank checked, then an SVD gives orthogonal output/input rotations and
   invertible control/measurement scalings with ``D12 = [0; I]``, ``D21 = [0 I]`` (Assumption 3).
3. ``D11 != 0``: kept; the formulas of Thm A.1 handle it (eq. (A.14), ``gamma > gamma_l``).

Assumptions 1, 2, 5 and 6 of App. A are checked up front and a violation raises
:class:`~inferctl.errors.AssumptionError` naming it.  Discrete-time plants are mapped to continuous
time by the norm-preserving bilinear map ``z = (a + s)/(a - s)``, ``a = 2 / ts_s``
(:mod:`inferctl.lti.bilinear`); the continuous controller is mapped back.  Because the map is a
change of variable on transfer functions, ``F_l(P_d, K_d)`` is exactly the image of
``F_l(P_c, K_c)``: same stability, same H-infinity norm, same optimal gamma.

The controller is returned for ``u = K y`` (the sign is inside ``P``), as in eq. (3.4), (3.12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.errors import AssumptionError, ConvergenceError, DataError
from inferctl.lti.bilinear import c2d_matrices, d2c_matrices, default_scale, omega_d_from_c
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hinf_norm
from inferctl.lti.riccati import care_stabilizing
from inferctl.lti.timebase import Discrete, TimeBase

_RANK_RTOL = 1e-10
_PBH_RTOL = 1e-9
_AXIS_RTOL = 1e-8
_EIG_PBH_RTOL = 1e-10
# Bracket floor of the gamma search, relative to the plant scale of :func:`_gamma_scale`.  Below
# about 1e-5 of that scale the central controller of an "exact solution" problem (gamma_opt = 0,
# App. A Remark 1) has such large gains that its closed loop no longer re-checks to 1e-6; 1e-4
# leaves a factor of 10 (measured on random square, minimum-phase P12 and P21 with the
# performance output scaled by 1e-3 .. 1e3: all re-checks pass down to 1e-5 of the scale).
_EXACT_FLOOR_RTOL = 1e-4


# ----------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class GammaFeasibility:
    """Outcome of the feasibility test of Thm A.1 at one ``gamma``.

    Attributes
    ----------
    gamma : float
        Tested level.
    feasible : bool
        True if a stabilizing controller with ``||F_l(P, K)||_inf < gamma`` exists.
    reason : str
        ``""`` if feasible, else which condition failed: ``"gamma <= gamma_l"``,
        ``"X: imaginary-axis eigenvalues"``, ``"X: X1 singular"``, ``"X not >= 0"``, the same for
        ``Y``, or ``"rho(XY) >= gamma^2"``.
    controller : control.StateSpace or None
        Central controller (``Phi = 0`` in Thm A.1) in the plant's time base, for ``u = K y``.
    rho_xy : float
        Spectral radius of ``X_inf Y_inf`` (``nan`` if not computed).
    """

    gamma: float
    feasible: bool
    reason: str
    controller: control.StateSpace | None = None
    rho_xy: float = math.nan


@dataclass(frozen=True)
class HinfSynthesisResult:
    """Result of :func:`hinfsyn`.

    Attributes
    ----------
    controller : control.StateSpace
        Central controller for ``u = K y``, same time base as the plant.
    gamma : float
        Level the controller was computed at (upper bracket times ``suboptimal``).
    gamma_lower : float
        Lower bracket (largest level found infeasible, or ``gamma_l`` of Thm A.1).
    closed_loop_norm : float
        ``||F_l(P, K)||_inf`` recomputed independently with :func:`~inferctl.lti.norms.hinf_norm`.
    closed_loop_poles : ndarray
        Poles of ``F_l(P, K)`` (s-plane or z-plane).
    iterations : tuple of (float, bool, str)
        Every tested ``(gamma, feasible, reason)`` in order.
    timebase : TimeBase
        Time base of plant and controller.
    """

    controller: control.StateSpace
    gamma: float
    gamma_lower: float
    closed_loop_norm: float
    closed_loop_poles: NDArray[np.complex128]
    iterations: tuple[tuple[float, bool, str], ...]
    timebase: TimeBase = field(repr=False)


# ----------------------------------------------------------------------------- normalization
@dataclass(frozen=True)
class _Normalized:
    """Plant with ``D12 = [0; I]``, ``D21 = [0 I]``, ``D22 = 0`` and the maps back."""

    A: NDArray
    B1: NDArray
    B2: NDArray
    C1: NDArray
    C2: NDArray
    D11: NDArray
    Tu: NDArray  # u = Tu u~
    Ty: NDArray  # y~ = Ty y
    D22: NDArray  # original D22 (continuous equivalent), undone by the loop shift
    ts_s: float | None  # sampling time if the original plant is discrete
    a: float | None  # bilinear scaling (rad/s)

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """``(n, m1, m2, p1, p2)``."""
        return (self.A.shape[0], self.B1.shape[1], self.B2.shape[1], self.C1.shape[0],
                self.C2.shape[0])


def _freq_text(w: float, ts_s: float | None, a: float | None) -> str:
    if ts_s is None or a is None:
        return f"omega = {w:.6g} rad/s ({w / (2 * math.pi):.6g} Hz)"
    wd = float(omega_d_from_c(abs(w), ts_s, a))
    return (f"on the unit circle at omega = {wd:.6g} rad/s ({wd / (2 * math.pi):.6g} Hz, "
            f"z = exp(j omega ts_s), ts_s = {ts_s:g} s)")


def _normalize(P: GeneralizedPlant) -> _Normalized:
    """Continuous equivalent, loop shift, rank checks and D12/D21 scaling (App. A, Assumption 2-4)."""
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (np.asarray(M, dtype=float) for M in P.blocks())
    for name, M in (("A", A), ("B", np.asarray(P.sys.B)), ("C", np.asarray(P.sys.C)),
                    ("D", np.asarray(P.sys.D))):
        if not np.all(np.isfinite(M)):
            raise DataError(f"generalized plant matrix {name} contains NaN or inf")
    tb = P.timebase
    ts_s = a = None
    if isinstance(tb, Discrete):
        ts_s, a = tb.ts_s, default_scale(tb.ts_s)
        B = np.hstack([B1, B2])
        C = np.vstack([C1, C2])
        D = np.block([[D11, D12], [D21, D22]])
        A, B, C, D = d2c_matrices(A, B, C, D, a)
        m1, p1 = B1.shape[1], C1.shape[0]
        B1, B2, C1, C2 = B[:, :m1], B[:, m1:], C[:p1], C[p1:]
        D11, D12, D21, D22 = D[:p1, :m1], D[:p1, m1:], D[p1:, :m1], D[p1:, m1:]
    p1, m2 = D12.shape
    p2, m1 = D21.shape
    disc = " of the bilinear (continuous) equivalent" if ts_s is not None else ""
    # Assumption 2: rank D12 = m2 (full column rank), rank D21 = p2 (full row rank)
    if p1 < m2:
        raise AssumptionError("rank D12", f"D12{disc} is {p1}x{m2}: fewer performance outputs than "
                              "controls, so it cannot have full column rank; add a control weight")
    U, s, Vt = np.linalg.svd(D12)
    if s.size == 0 or s[-1] <= _RANK_RTOL * max(s[0], np.finfo(float).tiny):
        raise AssumptionError("rank D12", f"D12{disc} ({p1}x{m2}) does not have full column rank "
                              f"(singular values {np.array2string(s, precision=3)}); every control "
                              "must be penalized directly in z (add a control weight)")
    Th12 = np.vstack([U[:, m2:].T, U[:, :m2].T])  # z~ = Th12 z: Th12 D12 Tu = [0; I]
    Tu = Vt.T / s[None, :]
    if m1 < p2:
        raise AssumptionError("rank D21", f"D21{disc} is {p2}x{m1}: fewer exogenous inputs than "
                              "measurements, so it cannot have full row rank; add sensor noise")
    U2, s2, Vt2 = np.linalg.svd(D21)
    if s2.size == 0 or s2[-1] <= _RANK_RTOL * max(s2[0], np.finfo(float).tiny):
        raise AssumptionError("rank D21", f"D21{disc} ({p2}x{m1}) does not have full row rank "
                              f"(singular values {np.array2string(s2, precision=3)}); every "
                              "measurement needs direct noise from w (add a sensor-noise input)")
    V = Vt2.T
    Wr = np.hstack([V[:, p2:], V[:, :p2]])  # w = Wr w~: Ty D21 Wr = [0 I]
    Ty = (U2 / s2[None, :]).T
    return _Normalized(A=A, B1=B1 @ Wr, B2=B2 @ Tu, C1=Th12 @ C1, C2=Ty @ C2,
                       D11=Th12 @ D11 @ Wr, Tu=Tu, Ty=Ty, D22=D22, ts_s=ts_s, a=a)


def _check_assumptions(N: _Normalized) -> None:
    """Assumptions 1, 5, 6 of App. A: stabilizable, detectable, no imaginary-axis zeros."""
    n, m1, m2, p1, p2 = N.dims
    if n == 0:
        return
    A = N.A
    lam, wl, vr = scipy.linalg.eig(A, left=True, right=True)
    nb2 = max(float(np.linalg.norm(N.B2, 2)), np.finfo(float).tiny)
    nc2 = max(float(np.linalg.norm(N.C2, 2)), np.finfo(float).tiny)

    # Scale-invariant PBH tests by eigenvectors: mode k is unreachable iff w_k^H B2 = 0 and
    # unobservable iff C2 v_k = 0.  Both are measured relative to ||B2||, ||C2|| and the
    # eigenvector norms, so neither the units of u and y (metres against amperes, a weight
    # gain of 1e6) nor a wide spread of the spectrum (kHz modes next to an integrator after
    # the bilinear map) can fool them.
    unst = np.flatnonzero(lam.real >= -_AXIS_RTOL * np.maximum(1.0, np.abs(lam)))
    for k in unst:
        lk = lam[k]
        reach = float(np.linalg.norm(wl[:, k].conj() @ N.B2)) / (float(np.linalg.norm(wl[:, k])) * nb2)
        if reach <= _EIG_PBH_RTOL:
            raise AssumptionError("stabilizable", f"(A, B2) is not stabilizable: mode {lk:.6g} "
                                  "is not reachable from the control input u; make the weight "
                                  "states of the loop controllable or remove them")
        obs = float(np.linalg.norm(N.C2 @ vr[:, k])) / (float(np.linalg.norm(vr[:, k])) * nc2)
        if obs <= _EIG_PBH_RTOL:
            raise AssumptionError("detectable", f"(C2, A) is not detectable: mode {lk:.6g} is "
                                  "not seen by the measurement y; weights on z (e.g. an "
                                  "integrator in W1) must sit inside the loop")
    # Assumption 5: zeros of P12 = unobservable modes of (C1a, A - B2 C1b) when D12 = [0; I]
    C1a, C1b = N.C1[: p1 - m2], N.C1[p1 - m2:]
    At = A - N.B2 @ C1b
    lt, vt = scipy.linalg.eig(At)
    nc1 = max(float(np.linalg.norm(C1a, 2)), np.finfo(float).tiny) if C1a.size else 1.0
    for k in np.flatnonzero(np.abs(lt.real) <= _AXIS_RTOL * np.maximum(1.0, np.abs(lt))):
        obs = (float(np.linalg.norm(C1a @ vt[:, k])) / (float(np.linalg.norm(vt[:, k])) * nc1)
               if C1a.shape[0] else 0.0)
        if obs <= _EIG_PBH_RTOL:
            raise AssumptionError("imaginary-axis zeros P12", "P12 (u -> z) has a zero "
                                  f"{_freq_text(float(lt[k].imag), N.ts_s, N.a)}; the H-infinity "
                                  "problem is singular there (e.g. an integrator on u without a "
                                  "matching pole); move the weight's pole off the axis")
    # Assumption 6: zeros of P21 = uncontrollable modes of (A - B1b C2, B1a) when D21 = [0 I]
    B1a, B1b = N.B1[:, : m1 - p2], N.B1[:, m1 - p2:]
    At = A - B1b @ N.C2
    lt, wt, _ = scipy.linalg.eig(At, left=True, right=True)
    nb1 = max(float(np.linalg.norm(B1a, 2)), np.finfo(float).tiny) if B1a.size else 1.0
    for k in np.flatnonzero(np.abs(lt.real) <= _AXIS_RTOL * np.maximum(1.0, np.abs(lt))):
        reach = (float(np.linalg.norm(wt[:, k].conj() @ B1a)) / (float(np.linalg.norm(wt[:, k])) * nb1)
                 if B1a.shape[1] else 0.0)
        if reach <= _EIG_PBH_RTOL:
            raise AssumptionError("imaginary-axis zeros P21", "P21 (w -> y) has a zero "
                                  f"{_freq_text(float(lt[k].imag), N.ts_s, N.a)}; the H-infinity "
                                  "problem is singular there; move the noise weight's zero off the axis")


def _gamma_l(N: _Normalized) -> float:
    """``gamma_l`` of Thm A.1 (a): ``max(sigma[D1111 D1112], sigma[D1111; D1121])``."""
    _, m1, m2, p1, p2 = N.dims
    top = N.D11[: p1 - m2, :]
    left = N.D11[:, : m1 - p2]
    st = float(np.linalg.norm(top, 2)) if top.size else 0.0
    sl = float(np.linalg.norm(left, 2)) if left.size else 0.0
    return max(st, sl)


def _gamma_scale(N: _Normalized) -> float:
    """Scale of ``w -> z`` of the normalized plant: a lower bound on ``||P11||_L-infinity``.

    ``max(||D11||, sigma_max(P11(j w_k)))`` at ``w = 0`` and at the moduli and imaginary parts of
    the eigenvalues of ``A`` (the candidate peaks of Bruinsma & Steinbuch 1990, step 1); points
    where ``j w I - A`` is numerically singular (poles on the axis) are skipped.  It is the level
    ``K = 0`` would give for a stable plant and scales exactly with ``z`` (and with the units of
    ``u``, ``y``, which the normalization has removed), so a floor relative to it is
    unit-independent.  ``0`` if ``P11 = 0`` at every sampled point.
    """
    n, m1, _, p1, _ = N.dims
    s = float(np.linalg.norm(N.D11, 2)) if N.D11.size else 0.0
    if n == 0 or m1 == 0 or p1 == 0:
        return s
    lam = np.linalg.eigvals(N.A)
    omegas = np.unique(np.concatenate([[0.0], np.abs(lam), np.abs(lam.imag)]))
    eye = np.eye(n)
    for w in omegas:
        M = 1j * w * eye - N.A
        if np.linalg.cond(M) > 1e12:
            continue
        G = N.C1 @ np.linalg.solve(M, N.B1) + N.D11
        s = max(s, float(np.linalg.norm(G, 2)))
    return s if math.isfinite(s) else 0.0


# ----------------------------------------------------------------------------- Thm A.1 at gamma
def _test_gamma(N: _Normalized, gamma: float, *, want_controller: bool) -> tuple[
        bool, str, float, tuple[NDArray, NDArray, NDArray, NDArray] | None]:
    """Run :func:`_test_gamma_raw`; a singular matrix counts as infeasible at this gamma."""
    try:
        with np.errstate(all="ignore"):
            return _test_gamma_raw(N, gamma, want_controller=want_controller)
    except np.linalg.LinAlgError as exc:
        return False, f"singular matrix ({exc})", math.nan, None


def _test_gamma_raw(N: _Normalized, gamma: float, *, want_controller: bool) -> tuple[
        bool, str, float, tuple[NDArray, NDArray, NDArray, NDArray] | None]:
    """Feasibility conditions of Thm A.1 (eq. (A.3)-(A.8)) and the central controller (A.13)-(A.22)."""
    n, m1, m2, p1, p2 = N.dims
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
    if gamma <= _gamma_l(N):
        return False, "gamma <= gamma_l", math.nan, None
    g2 = gamma * gamma
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D12 = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)])
    D21 = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)])
    D1d = np.hstack([D11, D12])  # D_{1.} of (A.3)
    Dd1 = np.vstack([D11, D21])  # D_{.1} of (A.4)
    R = D1d.T @ D1d
    R[:m1, :m1] -= g2 * np.eye(m1)
    Rt = Dd1 @ Dd1.T
    Rt[:p1, :p1] -= g2 * np.eye(p1)
    # X_inf, eq. (A.7): Ric([A - B R^-1 D1.' C1, -B R^-1 B'; -C1'(I - D1. R^-1 D1.')C1, ...])
    RiS = np.linalg.solve(R, np.hstack([D1d.T @ C1, B.T]))
    RiDC, RiB = RiS[:, :n], RiS[:, n:]
    rx = care_stabilizing(A - B @ RiDC, B @ RiB, C1.T @ C1 - C1.T @ D1d @ RiDC)
    if not rx.ok:
        return False, f"X: {rx.reason}", math.nan, None
    # Y_inf, eq. (A.8), the dual
    RtiS = np.linalg.solve(Rt, np.hstack([Dd1 @ B1.T, C]))
    RtiDB, RtiC = RtiS[:, :n], RtiS[:, n:]
    ry = care_stabilizing(A.T - C.T @ RtiDB, C.T @ RtiC, B1 @ B1.T - B1 @ Dd1.T @ RtiDB)
    if not ry.ok:
        return False, f"Y: {ry.reason}", math.nan, None
    X, Y = rx.X, ry.X
    assert X is not None and Y is not None
    for name, M in (("X", X), ("Y", Y)):
        ev = np.linalg.eigvalsh(M)
        if ev.size and ev[0] < -1e-9 * max(abs(ev[-1]), 1.0):
            return False, f"{name} not >= 0", math.nan, None
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if n else 0.0
    if not rho < g2 * (1.0 - 1e-12):
        return False, "rho(XY) >= gamma^2", rho, None
    if not want_controller:
        return True, "", rho, None
    # central controller, eq. (A.9)-(A.22) in the form of Zhou, Doyle & Glover (1996) Thm 17.1
    F = -RiDC - RiB @ X  # -R^-1 (D1.' C1 + B' X), eq. (A.10)
    Hm = -(B1 @ Dd1.T + Y @ C.T) @ np.linalg.inv(Rt)  # eq. (A.12)
    F12, F2 = F[m1 - p2: m1], F[m1:]
    H12, H2 = Hm[:, p1 - m2: p1], Hm[:, p1:]
    D1111 = D11[: p1 - m2, : m1 - p2]
    D1112 = D11[: p1 - m2, m1 - p2:]
    D1121 = D11[p1 - m2:, : m1 - p2]
    D1122 = D11[p1 - m2:, m1 - p2:]
    if D1111.size:
        W = np.linalg.solve(g2 * np.eye(p1 - m2) - D1111 @ D1111.T, D1112)
        Dh11 = -D1121 @ D1111.T @ W - D1122  # eq. (A.14)
    else:
        Dh11 = -D1122
    Zi = np.eye(n) - (Y @ X) / g2  # Z^{-1}, eq. (A.22)
    ZB = np.linalg.solve(Zi, np.hstack([B2 + H12, H2]))
    ZB2H12, ZH2 = ZB[:, :m2], ZB[:, m2:]
    C2F12 = C2 + F12
    # B^1 = -Z H2 + Z (B2 + H12) D^11;  C^1 = F2 - D^11 (C2 + F12);  A^ = A + B F - B^1 (C2 + F12)
    # (the factors D^12, D^21 of (A.15)-(A.16) cancel in the central controller Phi = 0)
    Bk = -ZH2 + ZB2H12 @ Dh11
    Ck = F2 - Dh11 @ C2F12
    Ak = A + B @ F - Bk @ C2F12
    return True, "", rho, (Ak, Bk, Ck, Dh11)


def _denormalize(N: _Normalized, K: tuple[NDArray, NDArray, NDArray, NDArray]) -> tuple[
        NDArray, NDArray, NDArray, NDArray]:
    """Undo the scalings and the loop shift: ``K0 = Tu K~ Ty``, ``K = K0 (I + D22 K0)^{-1}``."""
    Ak, Bk, Ck, Dk = K
    Bk, Ck, Dk = Bk @ N.Ty, N.Tu @ Ck, N.Tu @ Dk @ N.Ty
    if np.any(N.D22):
        E = np.eye(Dk.shape[0]) + Dk @ N.D22
        if 1.0 / np.linalg.cond(E) < 1e-12:
            raise ConvergenceError("loop shift: I + Dk D22 is singular; the controller is not "
                                   "well posed with this D22")
        ECk = np.linalg.solve(E, Ck)
        EDk = np.linalg.solve(E, Dk)
        Ak = Ak - Bk @ N.D22 @ ECk
        Bk = Bk - Bk @ N.D22 @ EDk
        Ck, Dk = ECk, EDk
    if N.ts_s is not None:
        assert N.a is not None
        Ak, Bk, Ck, Dk = c2d_matrices(Ak, Bk, Ck, Dk, N.a)
    return Ak, Bk, Ck, Dk


def lft_lower(P: GeneralizedPlant, K: control.StateSpace) -> control.StateSpace:
    """Return the closed loop ``F_l(P, K)`` for ``u = K y`` (:func:`inferctl.lti.lft.lft_lower`)."""
    from inferctl.lti.lft import lft_lower as _lft_lower

    if (K.noutputs, K.ninputs) != (P.n_u, P.n_y):
        raise DataError(f"controller must be {P.n_u}x{P.n_y} (u x y), got {K.noutputs}x{K.ninputs}")
    if not K.nstates and K.dt != P.sys.dt:  # a static gain carries no time base of its own
        K = control.ss(np.zeros((0, 0)), np.zeros((0, P.n_y)), np.zeros((P.n_u, 0)),
                       np.asarray(K.D, dtype=float), P.sys.dt)
    return _lft_lower(P, K)


def _controller_ss(N: _Normalized, K: tuple[NDArray, NDArray, NDArray, NDArray]) -> control.StateSpace:
    Ak, Bk, Ck, Dk = _denormalize(N, K)
    return control.ss(Ak, Bk, Ck, Dk, 0 if N.ts_s is None else N.ts_s)


def hinfsyn_gamma(P: GeneralizedPlant, gamma: float, *, check: bool = True) -> GammaFeasibility:
    """Feasibility at a fixed ``gamma`` (Thm A.1, 1(a)-(b)) and the central controller (Phi = 0).

    Parameters
    ----------
    P : GeneralizedPlant
        Generalized plant (continuous or discrete).
    gamma : float
        Level to test, ``> 0``.
    check : bool
        Check Assumptions 1, 5, 6 of App. A first (raises :class:`AssumptionError`).
    """
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        raise DataError(f"gamma must be a finite number > 0, got {gamma!r}")
    N = _normalize(P)
    if check:
        _check_assumptions(N)
    ok, reason, rho, K = _test_gamma(N, float(gamma), want_controller=True)
    ctrl = _controller_ss(N, K) if ok and K is not None else None
    return GammaFeasibility(float(gamma), ok, reason, ctrl, rho)


def hinfsyn(
    P: GeneralizedPlant,
    *,
    gamma_rel_tol: float = 1e-4,
    gamma_max: float | None = None,
    max_iter: int = 200,
    suboptimal: float = 1.0,
    check: bool = True,
) -> HinfSynthesisResult:
    """Near-optimal H-infinity controller by bisection on gamma (thesis App. A, Thm A.1).

    Parameters
    ----------
    P : GeneralizedPlant
        Generalized plant ``[w; u] -> [z; y]`` (eq. (A.2)), continuous or discrete time.
    gamma_rel_tol : float
        Relative width of the final bracket, ``gamma_u / gamma_lower - 1``.
    gamma_max : float, optional
        Largest level tried by the upward search (default: ``1e12`` times the first guess).
    max_iter : int
        Bound on the number of feasibility tests (bracketing and bisection together).
    suboptimal : float
        ``>= 1``; the controller is computed at ``suboptimal * gamma_u`` (better conditioned).
    check : bool
        Check the assumptions up front and re-check the result: closed loop stable and
        ``||F_l(P, K)||_inf <= gamma``; on a numerical failure gamma is raised slightly
        (bounded: at most 11 times, up to 1e8 x) before giving up.

    Notes
    -----
    When ``gamma_l = 0`` (Thm A.1 (a)) and the first level is feasible, the search looks down to
    a bracket floor ``1e-4 * s`` with ``s`` a lower bound on ``||P11||_L-infinity`` of the
    normalized plant (:func:`_gamma_scale`; scales with ``z``, independent of the units of
    ``u`` and ``y``).  If the floor is feasible, ``gamma_opt`` is below it, typically ``0``: the
    "exact solution" case of App. A Remark 1 (square ``P12``, ``P21`` without right-half-plane
    zeros).  The controller is then returned at ``gamma = 1e-4 * s`` (re-checked as always) with
    ``gamma_lower = 0``; smaller levels are not resolved because the central controller's gains
    grow without bound as ``gamma -> 0`` and its closed loop no longer re-checks.

    Returns
    -------
    HinfSynthesisResult

    Raises
    ------
    AssumptionError
        Violated assumption: ``"stabilizable"``, ``"detectable"``, ``"rank D12"``, ``"rank D21"``,
        ``"imaginary-axis zeros P12"``, ``"imaginary-axis zeros P21"``.
    ConvergenceError
        No feasible gamma up to ``gamma_max`` or within ``max_iter`` tests; the message gives the
        bracket and the tested levels.
    """
    if not (gamma_rel_tol > 0 and math.isfinite(gamma_rel_tol)):
        raise DataError(f"gamma_rel_tol must be > 0, got {gamma_rel_tol!r}")
    if not (suboptimal >= 1.0 and math.isfinite(suboptimal)):
        raise DataError(f"suboptimal must be >= 1, got {suboptimal!r}")
    N = _normalize(P)
    if check:
        _check_assumptions(N)
    trace: list[tuple[float, bool, str]] = []

    def test(g: float) -> bool:
        if len(trace) >= max_iter:
            raise ConvergenceError(
                f"hinfsyn: {max_iter} feasibility tests used up; bracket [{lo:.6g}, {hi:.6g}], "
                f"tested gammas {[f'{t[0]:.4g}' for t in trace[-8:]]} (last 8)")
        ok, reason, _, _ = _test_gamma(N, g, want_controller=False)
        trace.append((g, ok, reason))
        return ok

    gl = _gamma_l(N)
    lo, hi = gl, math.inf
    # bracket floor relative to the plant scale (Notes); a gamma_l below it (e.g. the round-off
    # D11 of the bilinear map, ~1e-18) gives no usable lower bound and is treated as 0
    scale = _gamma_scale(N)
    floor = _EXACT_FLOOR_RTOL * scale
    no_lower = gl <= floor
    g0 = 1.0 if no_lower else 2.0 * gl
    if floor == 0.0:
        floor = _EXACT_FLOOR_RTOL * g0
    gmax = g0 * 1e12 if gamma_max is None else float(gamma_max)
    if gmax <= gl:
        raise ConvergenceError(f"hinfsyn: gamma_max = {gmax:.6g} <= gamma_l = {gl:.6g} of Thm A.1; "
                               "no controller can reach it")
    g0 = min(g0, gmax)
    below_floor = False
    if test(g0):
        hi = g0
        # gamma_l gives no lower bound: look for an infeasible level above the bracket floor.
        # If the floor itself is feasible, gamma_opt is below it, typically 0: the "exact
        # solution" case of App. A Remark 1 (square P12, P21 without RHP zeros).  Levels below
        # the floor are not resolved: the controller is computed at the floor and gamma_lower
        # stays gamma_l (~0).
        if no_lower:
            if floor < hi and test(floor):
                hi, below_floor = floor, True
            elif floor < hi:
                lo = floor  # bisection (in log scale) between the floor and g0 below
            else:
                below_floor = True  # g0 <= floor is feasible already
    else:
        lo = g0
        g = g0
        while not math.isfinite(hi):
            if g >= gmax:
                raise ConvergenceError(
                    f"hinfsyn: no feasible gamma found up to gamma_max = {gmax:.6g} (tested "
                    f"{[f'{t[0]:.4g}: {t[2]}' for t in trace]}); check the weights or raise "
                    "gamma_max")
            g = min(4.0 * g, gmax)
            if test(g):
                hi = g
            else:
                lo = g
    # bisection in log scale (none when gamma_opt is below the bracket floor)
    while not below_floor and hi / lo - 1.0 > gamma_rel_tol:
        g = math.sqrt(lo * hi)
        if test(g):
            hi = g
        else:
            lo = g
    gamma = hi * suboptimal
    bumps = (1.0 + 10.0 * gamma_rel_tol, 1.0 + 100.0 * gamma_rel_tol,
             1.01, 1.1, 2.0, 4.0, 16.0, 1e2, 1e4, 1e6, 1e8)
    for k in range(len(bumps) + 1):
        ok, reason, _, Kn = _test_gamma(N, gamma, want_controller=True)
        trace.append((gamma, ok, reason))
        if ok and Kn is not None:
            K = _controller_ss(N, Kn)
            cl = lft_lower(P, K)
            poles = np.linalg.eigvals(np.asarray(cl.A)) if cl.nstates else np.zeros(0, complex)
            try:
                nr = hinf_norm(cl)
            except (ConvergenceError, np.linalg.LinAlgError, ValueError) as exc:
                # a near-optimal controller can make the closed loop too ill-conditioned for
                # the norm computation: count it as a failed re-check and raise gamma
                trace[-1] = (gamma, False, f"re-check failed: norm computation ({exc})")
            else:
                if not check or (nr.stable and nr.value <= gamma * (1.0 + 1e-6)):
                    return HinfSynthesisResult(K, gamma, lo, nr.value, poles, tuple(trace),
                                               P.timebase)
                trace[-1] = (gamma, False, "re-check failed: closed loop unstable" if not nr.stable
                             else f"re-check failed: ||F_l(P,K)|| = {nr.value:.6g} > gamma")
        if k < len(bumps):
            gamma = hi * suboptimal * bumps[k]
    raise ConvergenceError(
        f"hinfsyn: bisection bracket [{lo:.6g}, {hi:.6g}] but the controller failed its re-check "
        f"at every gamma up to {gamma:.6g} (last: {trace[-1][2]}); the problem is numerically "
        "ill-conditioned near the optimum: try suboptimal=1.1 or rescale the plant")
