"""The fixed-gamma test of thesis Thm A.1 and its central controller (App. A, eq. (A.3)-(A.22)).

The engine implements the general-plant formulas of Glover & Doyle (1988) in the form of
Zhou, Doyle & Glover (1996), Thm 17.1, which the thesis states as eq. (A.3)-(A.22) (after
McFarlane & Glover 1990, Thm 3.14), on the normalized plant of
:mod:`inferctl.design.hinf_plant`.  The conditions ``X, Y >= 0`` are judged against the
data-scaled round-off of each Riccati solution
(:func:`inferctl.lti.riccati.psd_within_roundoff`), which makes the test monotone in gamma.

The verdict is made on the canonical (LQG-balanced) copy of the plant
(:func:`inferctl.design.hinf_canonical.canonical_coordinates`), so that it, and the tolerances of
the ``X, Y >= 0`` tests, do not depend on the realization the user gave; ``rho(X Y)`` is
invariant anyway.  The central controller is formed from orthonormal bases of the two stable
Riccati subspaces in descriptor form (:func:`_descriptor_controller`), never from ``X``,
``Y`` or ``Z = (I - Y X / gamma^2)^-1``, which grow without bound at the optimal gamma.
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.design.hinf_plant import NormalizedPlant, gamma_l
from inferctl.errors import ConvergenceError
from inferctl.lti.bilinear import c2d_matrices
from inferctl.lti.realization import balance_states
from inferctl.lti.riccati import care_stabilizing, psd_within_roundoff

__all__ = ["GammaTest", "Matrices4", "controller_ss", "feasibility_at"]

#: reciprocal condition of the controller's descriptor matrix ``E`` below which it is singular
_E_RCOND_MIN = 1e-14

Matrices4 = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
#: ``(feasible, reason, rho(X Y), central controller of the normalized plant or None)``
GammaTest = tuple[bool, str, float, Matrices4 | None]


def feasibility_at(
    N: NormalizedPlant, gamma: float, *, want_controller: bool, own_coordinates: bool = False,
) -> GammaTest:
    """Feasibility of Thm A.1 at one ``gamma`` on the normalized plant (and the central controller).

    A singular matrix counts as infeasible at this gamma.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant (:func:`inferctl.design.hinf_plant.normalize`).
    gamma : float
        Level, ``> 0``.
    want_controller : bool
        Also form the central controller (eq. (A.13)-(A.22)) of the normalized plant.
    own_coordinates : bool
        Compute the controller in the plant's own (diagonally balanced) state coordinates
        instead of the canonical ones of :func:`inferctl.design.hinf_canonical.canonical_coordinates`.
        Both give the same transfer function in exact arithmetic; which is more accurate
        depends on the plant (a dense canonical realization resolves slow poles next to a
        large ``||A||`` less well than a triangular one).  The verdict is always the canonical one.

    Returns
    -------
    GammaTest
        ``(feasible, reason, rho(XY), controller matrices or None)``.
    """
    try:
        with np.errstate(all="ignore"):
            return _test_gamma_raw(N, gamma, want_controller=want_controller,
                                   own_coordinates=own_coordinates)
    except np.linalg.LinAlgError as exc:
        return False, f"singular matrix ({exc})", math.nan, None


_RiccatiData = tuple[NDArray, NDArray, NDArray]


def _riccati_data(N: NormalizedPlant, g2: float) -> tuple[_RiccatiData, _RiccatiData, tuple[NDArray, ...]]:
    """Return the data ``(A, P, Q)`` of the X and Y Riccati equations (A.7), (A.8) and factors."""
    n, m1, m2, p1, p2 = N.dims
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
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
    xdata = (A - B @ RiDC, B @ RiB, C1.T @ C1 - C1.T @ D1d @ RiDC)
    # Y_inf, eq. (A.8), the dual
    RtiS = np.linalg.solve(Rt, np.hstack([Dd1 @ B1.T, C]))
    RtiDB, RtiC = RtiS[:, :n], RtiS[:, n:]
    ydata = (A.T - C.T @ RtiDB, C.T @ RtiC, B1 @ B1.T - B1 @ Dd1.T @ RtiDB)
    return xdata, ydata, (RiDC, RiB, Rt, Dd1)


def _verdict(N: NormalizedPlant, gamma: float) -> tuple[bool, str, float]:
    """Feasibility conditions of Thm A.1 (eq. (A.3)-(A.8)) on one realization of the plant."""
    n = N.dims[0]
    g2 = gamma * gamma
    xdata, ydata, _ = _riccati_data(N, g2)
    rx = care_stabilizing(*xdata)
    if not rx.ok:
        return False, f"X: {rx.reason}", math.nan
    ry = care_stabilizing(*ydata)
    if not ry.ok:
        return False, f"Y: {ry.reason}", math.nan
    X, Y = rx.X, ry.X
    assert X is not None and Y is not None
    # X, Y >= 0 up to their data-scaled round-off (a fixed threshold is not monotone in gamma),
    # judged in balanced state coordinates: X transforms with t, the dual Y with 1/t
    t = N.state_scaling
    for name, res, data, sc in (("X", rx, xdata, t), ("Y", ry, ydata, 1.0 / t)):
        if not psd_within_roundoff(res, *data, scaling=sc):
            return False, f"{name} not >= 0", math.nan
    # rho(XY) is the same in every state coordinates (X Y -> T^-1 X Y T)
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if n else 0.0
    if not rho < g2 * (1.0 - 1e-12):
        return False, "rho(XY) >= gamma^2", rho
    return True, "", rho


def _test_gamma_raw(
    N: NormalizedPlant, gamma: float, *, want_controller: bool, own_coordinates: bool,
) -> GammaTest:
    """Verdict of Thm A.1 on the canonical realization, and the central controller."""
    if gamma <= gamma_l(N):
        return False, "gamma <= gamma_l", math.nan, None
    canonical = N.canonical if N.canonical is not None else N
    ok, reason, rho = _verdict(canonical, gamma)
    if not ok or not want_controller:
        return ok, reason, rho, None
    if not own_coordinates:
        N = canonical
    g2 = gamma * gamma
    xdata, ydata, (RiDC, RiB, Rt, Dd1) = _riccati_data(N, g2)
    Dh11 = _dh11(N.D11, g2, N.dims[2], N.dims[4])
    K = _descriptor_controller(N, g2, xdata, ydata, RiDC, RiB, Rt, Dd1, Dh11)
    if K is None:
        K = _observer_controller(N, g2, xdata, ydata, RiDC, RiB, Rt, Dd1, Dh11)
    if K is None:
        return False, "controller: no stabilizing Riccati solution in these coordinates", rho, None
    return True, "", rho, K


def _observer_controller(
    N: NormalizedPlant, g2: float, xdata: _RiccatiData, ydata: _RiccatiData, RiDC: NDArray,
    RiB: NDArray, Rt: NDArray, Dd1: NDArray, Dh11: NDArray,
) -> Matrices4 | None:
    """Central controller of eq. (A.9)-(A.22) from ``X``, ``Y`` and ``Z`` (the fallback form).

    Zhou, Doyle & Glover (1996), Thm 17.1: ``B^1 = -Z H2 + Z (B2 + H12) D^11``,
    ``C^1 = F2 - D^11 (C2 + F12)``, ``A^ = A + B F - B^1 (C2 + F12)`` (the factors ``D^12``,
    ``D^21`` of (A.15)-(A.16) cancel in the central controller ``Phi = 0``).  Used when the
    descriptor matrix of :func:`_descriptor_controller` is numerically singular.
    """
    n, m1, m2, p1, p2 = N.dims
    A, B1, B2, C2 = N.A, N.B1, N.B2, N.C2
    rx, ry = care_stabilizing(*xdata), care_stabilizing(*ydata)
    if rx.X is None or ry.X is None:
        return None
    X, Y = rx.X, ry.X
    B = np.hstack([B1, B2])
    C = np.vstack([N.C1, C2])
    F = -RiDC - RiB @ X  # -R^-1 (D1.' C1 + B' X), eq. (A.10)
    Hm = -np.linalg.solve(Rt, Dd1 @ B1.T + C @ Y).T  # eq. (A.12) (Rt = Rt')
    F12, F2 = F[m1 - p2: m1], F[m1:]
    H12, H2 = Hm[:, p1 - m2: p1], Hm[:, p1:]
    Zi = np.eye(n) - (Y @ X) / g2  # Z^{-1}, eq. (A.22)
    ZB = np.linalg.solve(Zi, np.hstack([B2 + H12, H2]))
    C2F12 = C2 + F12
    Bk = -ZB[:, m2:] + ZB[:, :m2] @ Dh11
    Ck = F2 - Dh11 @ C2F12
    Ak = A + B @ F - Bk @ C2F12
    return Ak, Bk, Ck, Dh11


def _dh11(D11: NDArray, g2: float, m2: int, p2: int) -> NDArray:
    """``D^11`` of the central controller, eq. (A.14)."""
    p1, m1 = D11.shape
    D1111 = D11[: p1 - m2, : m1 - p2]
    D1112 = D11[: p1 - m2, m1 - p2:]
    D1121 = D11[p1 - m2:, : m1 - p2]
    D1122 = D11[p1 - m2:, m1 - p2:]
    if D1111.size:
        W = np.linalg.solve(g2 * np.eye(p1 - m2) - D1111 @ D1111.T, D1112)
        return -D1121 @ D1111.T @ W - D1122
    return -D1122


def _stable_basis(A: NDArray, P: NDArray, Q: NDArray) -> tuple[NDArray, NDArray] | None:
    """Orthonormal basis ``[X1; X2]`` of the stable subspace of ``[[A, -P], [-Q, -A']]``.

    ``X = X2 X1^-1`` is the stabilizing Riccati solution; the basis stays well conditioned when
    ``X1`` is nearly singular (``X`` nearly unbounded, next to the optimal gamma).
    """
    n = A.shape[0]
    H = np.block([[A, -0.5 * (P + P.T)], [-0.5 * (Q + Q.T), -A.T]])
    # symplectic diagonal scaling diag(d, 1/d) (as in inferctl.lti.riccati): the subspace of
    # the scaled Hamiltonian is [X1~; X2~], that of H is [d X1~; X2~ / d]
    _, (sc, _) = scipy.linalg.matrix_balance(H, permute=False, separate=True)
    sc = np.asarray(sc, dtype=float)
    d = np.exp2(np.round(np.log2(np.sqrt(sc[:n] / sc[n:]))))
    Hs = np.block([[A * (1.0 / d)[:, None] * d[None, :], H[:n, n:] / d[:, None] / d[None, :]],
                   [H[n:, :n] * d[:, None] * d[None, :], -(A * (1.0 / d)[:, None] * d[None, :]).T]])
    try:
        _, Zs, sdim = scipy.linalg.schur(Hs, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        return None
    if sdim != n:
        return None
    return Zs[:n, :n] * d[:, None], Zs[n:, :n] / d[:, None]


def _descriptor_controller(
    N: NormalizedPlant, g2: float, xdata: _RiccatiData, ydata: _RiccatiData, RiDC: NDArray,
    RiB: NDArray, Rt: NDArray,
    Dd1: NDArray, Dh11: NDArray,
) -> Matrices4 | None:
    """Central controller (``Phi = 0``) of Thm A.1 from the stable bases, without ``X``, ``Y``, ``Z``.

    The controller of eq. (A.9)-(A.22) (Zhou, Doyle & Glover 1996, Thm 17.1) is
    ``x' = A^ x + B^1 y``, ``u = C^1 x + D^11 y`` with ``A^ = A + B F - B^1 (C2 + F12)``,
    ``B^1 = Z (-H2 + (B2 + H12) D^11)``, ``C^1 = F2 - D^11 (C2 + F12)``.  With ``x = X1 xi``
    and the row operation ``Y1' Z^-1`` it becomes the descriptor system
    ``E xi' = Ad xi + Bd y``, ``u = Cd xi + D^11 y``:
    ``E = Y1' X1 - Y2' X2 / gamma^2`` (the ``Z^-1`` of eq. (A.22) between the bases),
    ``E Lx = Y1' (A X1 + B F X1) + Y2' (Qx X1 + Ax' X2) / gamma^2`` (``Lx`` the stable block of
    the X Hamiltonian, whose second block row gives ``X2 Lx = -Qx X1 - Ax' X2``),
    ``Bd = -Y1' H2 + (Y1' B2 + Y1' H12) D^11``, ``Ad = E Lx - Bd (C2 X1 + F12 X1)``,
    ``Cd = F2 X1 - D^11 (C2 X1 + F12 X1)``, where ``F X1 = -R^-1 (D1.' C1 X1 + B' X2)`` and
    ``Y1' H = -(Y1' B1 D.1' + Y2' C') R~^-1``.  Near the optimal gamma ``X`` (or ``Y``, or
    ``Z``) grows without bound, and forming them loses the slow modes of the controller to
    round-off (a weight pole at 2e-7 rad/s next to gains of 1e5); the bases stay orthonormal.
    The descriptor system is made a state-space one through the SVD ``E = U S V'``
    (``xi = V eta``: rows of ``U' [Ad, Bd]`` divided by ``S``).  See ``docs/norms.md``.

    Returns
    -------
    tuple of ndarray or None
        ``(Ak, Bk, Ck, Dk)`` of the normalized plant, or None if a basis is missing or ``E``
        is numerically singular.
    """
    n, m1, m2, p1, p2 = N.dims
    A, B1, B2, C1, C2 = N.A, N.B1, N.B2, N.C1, N.C2
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, p2)), np.zeros((m2, 0)), Dh11
    bx, by = _stable_basis(*xdata), _stable_basis(*ydata)
    if bx is None or by is None:
        return None
    (X1, X2), (Y1, Y2) = bx, by
    Ax, _, Qx = xdata
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    FX1 = -RiDC @ X1 - RiB @ X2  # F X1, F of eq. (A.10)
    YH = -np.linalg.solve(Rt, Dd1 @ B1.T @ Y1 + C @ Y2).T  # Y1' H, H of eq. (A.12) (Rt = Rt')
    Bd = -YH[:, p1:] + (Y1.T @ B2 + YH[:, p1 - m2: p1]) @ Dh11
    Cx = C2 @ X1 + FX1[m1 - p2: m1]
    Cd = FX1[m1:] - Dh11 @ Cx
    E = Y1.T @ X1 - (Y2.T @ X2) / g2
    ELx = Y1.T @ (A @ X1 + B @ FX1) + (Y2.T @ (Qx @ X1 + Ax.T @ X2)) / g2
    Ad = ELx - Bd @ Cx
    U, sv, Vt = np.linalg.svd(E)
    if not (sv[-1] > _E_RCOND_MIN * sv[0]):
        return None
    Ak = (U.T @ Ad @ Vt.T) / sv[:, None]
    Bk = (U.T @ Bd) / sv[:, None]
    Ck = Cd @ Vt.T
    return Ak, Bk, Ck, Dh11


def _denormalize(N: NormalizedPlant, K: Matrices4) -> Matrices4:
    """Undo the scalings and the loop shift: ``K0 = Tu K~ Ty``, ``K = K0 (I + D22 K0)^{-1}``.

    The controller state is diagonally balanced (:func:`inferctl.lti.realization.balance_states`).
    """
    Ak, Bk, Ck, Dk = K
    Bk, Ck, Dk = Bk @ N.Ty, N.Tu @ Ck, N.Tu @ Dk @ N.Ty
    if Ak.size:
        t = balance_states(Ak, Bk, Ck)
        Ak, Bk, Ck = Ak * (1.0 / t)[:, None] * t[None, :], Bk / t[:, None], Ck * t[None, :]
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


def controller_ss(N: NormalizedPlant, K: Matrices4) -> control.StateSpace:
    """Return the controller of the original plant from one of the normalized plant.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.
    K : tuple of ndarray
        ``(Ak, Bk, Ck, Dk)`` of the normalized (continuous) problem.

    Returns
    -------
    control.StateSpace
        Controller for ``u = K y`` in the plant's time base.

    Raises
    ------
    ConvergenceError
        If the loop shift is singular.
    """
    Ak, Bk, Ck, Dk = _denormalize(N, K)
    return control.ss(Ak, Bk, Ck, Dk, 0 if N.ts_s is None else N.ts_s)
