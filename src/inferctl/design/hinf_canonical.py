"""Realization-independent state coordinates for H-infinity synthesis (LQG balancing).

Every realization of one generalized plant (any state similarity; any scaling of ``u`` and
``y``, which the ``D12``/``D21`` normalization of :mod:`inferctl.design.hinf_plant` turns into
rotations) is mapped to the same LQG-balanced realization (Jonckheere & Silverman 1983), up to
the round-off of the transformation, so that the feasibility verdicts of thesis Thm A.1 and
their tolerances do not depend on the realization the user gave.  See ``docs/norms.md``,
"Realization-independent H-infinity synthesis".
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.lti.realization import balance_states
from inferctl.lti.riccati import care

__all__ = ["canonical_coordinates"]

# smallest LQG characteristic value, relative to the largest, for which the balancing
# transformation is used (below it the realization is numerically not minimal)
_LQG_SIGMA_RTOL = 1e-12


def canonical_coordinates(
    A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """State coordinates that do not depend on the realization: LQG balancing (Jonckheere 1983).

    With ``Pc`` the stabilizing solution of ``A' P + P A - P B B' P + C' C = 0`` and ``Qf`` that
    of the dual ``A Q + Q A' - Q C' C Q + B B' = 0``, a state similarity ``x = T x_b`` maps
    ``Pc -> T' Pc T`` and ``Qf -> T^-1 Qf T^-T``; the ``T`` that makes both equal to one
    diagonal ``Sigma`` (the LQG characteristic values, ``Sigma^2 = eig(Pc Qf)``) is unique up to
    the signs of its columns for distinct values.  So every realization of one plant (and every
    orthogonal rotation of its inputs and outputs, which leaves ``B B'`` and ``C' C`` alone) is
    mapped to the same ``(A_b, B_b, C_b)``, up to round-off of this one transformation.  Both
    Riccati equations have stabilizing solutions whenever ``(A, B)`` is stabilizable and
    ``(C, A)`` detectable, i.e. for every plant that passes App. A Assumption 1, and they are
    positive definite for a minimal realization.  If ``Pc`` or ``Qf`` is numerically singular
    (a realization that is not minimal) the diagonal balancing of
    :func:`inferctl.lti.realization.balance_states` is used instead (exact, powers of two).
    See ``docs/norms.md``, "Realization-independent H-infinity synthesis".

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B : ndarray, shape (n, m)
        All inputs ``[B1 B2]``.
    C : ndarray, shape (p, n)
        All outputs ``[C1; C2]``.

    Returns
    -------
    A_b, B_b, C_b : ndarray
        ``(T^-1 A T, T^-1 B, C T)``.
    t : ndarray, shape (n,)
        ``ones(n)`` after LQG balancing (the states are already balanced), or the diagonal
        scaling of the fallback, used by the ``X, Y >= 0`` tests.
    """
    n = A.shape[0]
    if n == 0:
        return A, B, C, np.ones(0)
    fac = _lqg_balancing(A, B, C)
    if fac is None:
        t = balance_states(A, B, C)
        return A, B, C, t
    T, Ti = fac
    return Ti @ A @ T, Ti @ B, C @ T, np.ones(n)


def _lqg_balancing(
    A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """``(T, T^-1)`` of LQG balancing, or None if a Riccati solution is not positive definite."""
    n = A.shape[0]
    # precondition the data by similarities that lose nothing: the real Schur form (orthogonal,
    # backward stable) and a power-of-two diagonal balancing of it.  The non-normality that a
    # badly conditioned realization adds shows up as large entries above the diagonal of the
    # Schur factor, which the diagonal scaling grades away, so that the two Riccati equations
    # are solved on well-scaled matrices.
    S, Q = scipy.linalg.schur(A, output="real")
    BQ, CQ = Q.T @ B, C @ Q
    d = balance_states(S, BQ, CQ)
    Ad = S * (1.0 / d)[:, None] * d[None, :]
    Bd, Cd = BQ / d[:, None], CQ * d[None, :]
    rc = care(Ad, Bd, Cd.T @ Cd, np.eye(Bd.shape[1]))
    rf = care(Ad.T, Cd.T, Bd @ Bd.T, np.eye(Cd.shape[0]))
    if not (rc.ok and rf.ok) or rc.X is None or rf.X is None:
        return None
    try:
        R = np.linalg.cholesky(0.5 * (rc.X + rc.X.T)).T  # Pc = R' R
        L = np.linalg.cholesky(0.5 * (rf.X + rf.X.T))  # Qf = L L'
    except np.linalg.LinAlgError:
        return None
    U, sig, Vt = np.linalg.svd(R @ L)
    if sig[-1] <= _LQG_SIGMA_RTOL * sig[0]:
        return None
    # sign convention: the largest entry of each column of U is positive (deterministic output)
    sgn = np.sign(U[np.argmax(np.abs(U), axis=0), np.arange(n)])
    sgn[sgn == 0] = 1.0
    U, Vt = U * sgn[None, :], Vt * sgn[:, None]
    r = 1.0 / np.sqrt(sig)
    T = (L @ Vt.T) * r[None, :]  # x_d = T x_b
    Ti = (U.T @ R) * r[:, None]
    return Q @ (T * d[:, None]), (Ti / d[None, :]) @ Q.T
