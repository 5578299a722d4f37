"""The fixed-gamma test of thesis Thm A.1 and its central controller (App. A, eq. (A.3)-(A.22)).

The engine implements the general-plant formulas of Glover & Doyle (1988) in the form of
Zhou, Doyle & Glover (1996), Thm 17.1, which the thesis states as eq. (A.3)-(A.22) (after
McFarlane & Glover 1990, Thm 3.14), on the normalized plant of
:mod:`inferctl.design.hinf_plant`.  The conditions ``X, Y >= 0`` are judged against the
data-scaled round-off of each Riccati solution
(:func:`inferctl.lti.riccati.psd_within_roundoff`), which makes the test monotone in gamma.
"""

from __future__ import annotations

import math

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.hinf_plant import NormalizedPlant, gamma_l
from inferctl.errors import ConvergenceError
from inferctl.lti.bilinear import c2d_matrices
from inferctl.lti.realization import balance_states
from inferctl.lti.riccati import care_stabilizing, psd_within_roundoff

__all__ = ["GammaTest", "Matrices4", "controller_ss", "feasibility_at"]

Matrices4 = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
#: ``(feasible, reason, rho(X Y), central controller of the normalized plant or None)``
GammaTest = tuple[bool, str, float, Matrices4 | None]


def feasibility_at(N: NormalizedPlant, gamma: float, *, want_controller: bool) -> GammaTest:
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

    Returns
    -------
    GammaTest
        ``(feasible, reason, rho(XY), controller matrices or None)``.
    """
    try:
        with np.errstate(all="ignore"):
            return _test_gamma_raw(N, gamma, want_controller=want_controller)
    except np.linalg.LinAlgError as exc:
        return False, f"singular matrix ({exc})", math.nan, None


def _test_gamma_raw(N: NormalizedPlant, gamma: float, *, want_controller: bool) -> GammaTest:
    """Feasibility conditions of Thm A.1 (eq. (A.3)-(A.8)) and the central controller (A.13)-(A.22)."""
    n, m1, m2, p1, p2 = N.dims
    A, B1, B2, C1, C2, D11 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11
    if gamma <= gamma_l(N):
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
    xdata = (A - B @ RiDC, B @ RiB, C1.T @ C1 - C1.T @ D1d @ RiDC)
    rx = care_stabilizing(*xdata)
    if not rx.ok:
        return False, f"X: {rx.reason}", math.nan, None
    # Y_inf, eq. (A.8), the dual
    RtiS = np.linalg.solve(Rt, np.hstack([Dd1 @ B1.T, C]))
    RtiDB, RtiC = RtiS[:, :n], RtiS[:, n:]
    ydata = (A.T - C.T @ RtiDB, C.T @ RtiC, B1 @ B1.T - B1 @ Dd1.T @ RtiDB)
    ry = care_stabilizing(*ydata)
    if not ry.ok:
        return False, f"Y: {ry.reason}", math.nan, None
    X, Y = rx.X, ry.X
    assert X is not None and Y is not None
    # X, Y >= 0 up to their data-scaled round-off (a fixed threshold is not monotone in gamma),
    # judged in balanced state coordinates: X transforms with t, the dual Y with 1/t
    t = N.state_scaling
    for name, res, data, sc in (("X", rx, xdata, t), ("Y", ry, ydata, 1.0 / t)):
        if not psd_within_roundoff(res, *data, scaling=sc):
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


def _denormalize(N: NormalizedPlant, K: Matrices4, *, plant_coordinates: bool) -> Matrices4:
    """Undo the scalings and the loop shift: ``K0 = Tu K~ Ty``, ``K = K0 (I + D22 K0)^{-1}``.

    The controller state is put in the plant's own state coordinates (``x_k -> T x_k``, the
    inverse of :func:`inferctl.design.hinf_plant.canonical_coordinates`) or left in the canonical
    ones, diagonally balanced (:func:`inferctl.lti.realization.balance_states`).
    """
    Ak, Bk, Ck, Dk = K
    Bk, Ck, Dk = Bk @ N.Ty, N.Tu @ Ck, N.Tu @ Dk @ N.Ty
    if plant_coordinates and N.T is not None and N.Ti is not None:
        Ak, Bk, Ck = N.T @ Ak @ N.Ti, N.T @ Bk, Ck @ N.Ti
    elif Ak.size:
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


def controller_ss(N: NormalizedPlant, K: Matrices4, *, plant_coordinates: bool = True) -> control.StateSpace:
    """Return the controller of the original plant from one of the normalized plant.

    Parameters
    ----------
    N : NormalizedPlant
        Normalized plant.
    K : tuple of ndarray
        ``(Ak, Bk, Ck, Dk)`` of the normalized (continuous) problem.
    plant_coordinates : bool
        Realize the controller state in the plant's state coordinates (an observer of the
        plant state); if False, in the canonical coordinates of
        :func:`inferctl.design.hinf_plant.canonical_coordinates`, diagonally balanced.  Both
        are the same transfer function; they differ only in round-off.

    Returns
    -------
    control.StateSpace
        Controller for ``u = K y`` in the plant's time base.

    Raises
    ------
    ConvergenceError
        If the loop shift is singular.
    """
    Ak, Bk, Ck, Dk = _denormalize(N, K, plant_coordinates=plant_coordinates)
    return control.ss(Ak, Bk, Ck, Dk, 0 if N.ts_s is None else N.ts_s)
