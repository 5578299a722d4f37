"""Stabilizing solutions of continuous algebraic Riccati equations from the Hamiltonian.

The ARE of thesis eq. (A.5)-(A.6),

    X A + A^T X - X P X + Q = 0,   Re lambda(A - P X) < 0,

with symmetric but possibly *indefinite* ``P`` and ``Q`` (the H-infinity case, eq. (A.7)-(A.8)),
is solved through the stable invariant subspace of its Hamiltonian matrix

    H = [[A, -P], [-Q, -A^T]]

(Zhou, Doyle & Glover 1996, Sec. 13.1; Laub 1979).  A symplectic diagonal scaling balances ``H``,
an ordered real Schur form (``scipy.linalg.schur(..., sort="lhp")``) gives an orthonormal basis
``[X1; X2]`` of the stable subspace, and ``X = X2 X1^{-1}``.

Failures are *returned*, not raised: the gamma iteration of App. A needs to know why a Riccati
equation has no stabilizing solution at a given gamma (eigenvalues on or near the imaginary axis,
``X1`` singular or ill-conditioned), so :class:`RiccatiResult` carries ``ok`` and ``reason``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

#: relative distance of a Hamiltonian eigenvalue to the imaginary axis below which it counts as on it
IMAG_AXIS_RTOL = 1e-10
#: reciprocal condition number of ``X1`` below which the stable subspace is not a graph
X1_RCOND_MIN = 1e-13
_EPS = float(np.finfo(float).eps)

__all__ = [
    "IMAG_AXIS_RTOL",
    "X1_RCOND_MIN",
    "RiccatiResult",
    "care",
    "care_stabilizing",
    "psd_within_roundoff",
    "roundoff_bound",
]


@dataclass(frozen=True)
class RiccatiResult:
    """Outcome of a Hamiltonian-based ARE solve.

    Attributes
    ----------
    X : ndarray or None
        Symmetric stabilizing solution, ``None`` if ``ok`` is False.
    ok : bool
        True if the stabilizing solution exists (to the stated tolerances).
    reason : str
        ``""`` if ok, else ``"imaginary-axis eigenvalues"``, ``"X1 singular"`` or
        ``"non-finite"``.
    min_abs_real : float
        Smallest ``|Re lambda(H)|`` relative to ``||H||`` (distance to the imaginary axis).
    rcond_X1 : float
        Reciprocal 1-norm condition estimate of ``X1`` (``0`` if not computed).
    sep : float
        Smallest ``|Re lambda(H)|`` (absolute), the separation used by :func:`roundoff_bound`;
        ``0`` if not computed.
    """

    X: NDArray[np.float64] | None
    ok: bool
    reason: str
    min_abs_real: float
    rcond_X1: float
    sep: float = 0.0


def _symplectic_scaling(A: NDArray, P: NDArray, Q: NDArray) -> NDArray[np.float64]:
    """Return a power-of-two diagonal ``d`` so that ``diag(d, 1/d)`` balances ``H`` (symplectically)."""
    n = A.shape[0]
    H = np.block([[A, -P], [-Q, -A.T]])
    _, (s, _) = sla.matrix_balance(H, permute=False, separate=True)
    s = np.asarray(s, dtype=float)
    # a Hamiltonian-preserving similarity must be diag(D, D^{-1}): combine both halves' scalings
    d = np.sqrt(s[:n] / s[n:])
    return np.exp2(np.round(np.log2(d)))


def care_stabilizing(
    A: NDArray[np.float64],
    P: NDArray[np.float64],
    Q: NDArray[np.float64],
    *,
    balance: bool = True,
    imag_rtol: float = IMAG_AXIS_RTOL,
) -> RiccatiResult:
    """Stabilizing solution of ``X A + A^T X - X P X + Q = 0`` (thesis eq. (A.5)-(A.6)).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    P, Q : ndarray, shape (n, n)
        Symmetric quadratic and constant terms; indefinite allowed.
    balance : bool
        Apply a symplectic diagonal scaling ``diag(D, D^{-1})`` to the Hamiltonian first.
    imag_rtol : float
        Eigenvalues with ``|Re lambda| <= imag_rtol * ||H||`` count as on the imaginary axis.

    Returns
    -------
    RiccatiResult
        Solution and diagnostics; never raises on a non-existing solution.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    P = 0.5 * (np.asarray(P, dtype=float) + np.asarray(P, dtype=float).T)
    Q = 0.5 * (np.asarray(Q, dtype=float) + np.asarray(Q, dtype=float).T)
    if n == 0:
        return RiccatiResult(np.zeros((0, 0)), True, "", np.inf, 1.0)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        return RiccatiResult(None, False, "non-finite", 0.0, 0.0)
    d = _symplectic_scaling(A, P, Q) if balance else np.ones(n)
    # H~ = T^{-1} H T with T = diag(D, D^{-1}): A~ = D^{-1} A D, P~ = D^{-1} P D^{-1}, Q~ = D Q D
    At = A * (1.0 / d)[:, None] * d[None, :]
    Pt = P * (1.0 / d)[:, None] * (1.0 / d)[None, :]
    Qt = Q * d[:, None] * d[None, :]
    H = np.block([[At, -Pt], [-Qt, -At.T]])
    hnorm = max(float(np.linalg.norm(H, 1)), np.finfo(float).tiny)
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):
        # LAPACK trsen could not reorder: eigenvalues too close to the imaginary axis / each other
        return RiccatiResult(None, False, "imaginary-axis eigenvalues", 0.0, 0.0)
    ev = _quasi_tri_eigvals(T)
    min_re = float(np.min(np.abs(ev.real))) / hnorm
    if sdim != n or min_re <= imag_rtol:
        return RiccatiResult(None, False, "imaginary-axis eigenvalues", min_re, 0.0)
    X1 = Z[:n, :n]
    X2 = Z[n:, :n]
    lu = sla.lu_factor(X1, check_finite=False)
    rc = _rcond_from_lu(lu, X1)
    if not np.isfinite(rc) or rc < X1_RCOND_MIN:
        return RiccatiResult(None, False, "X1 singular", min_re, float(rc))
    # X~ = X2 X1^{-1}  <=>  X1^T X~^T = X2^T
    try:
        Xt = np.linalg.solve(X1.T, X2.T).T
    except np.linalg.LinAlgError:
        return RiccatiResult(None, False, "X1 singular", min_re, 0.0)
    Xt = 0.5 * (Xt + Xt.T)
    # stable subspace of H~ is T^{-1} [X1; X2] = [D^{-1} X1; D X2], so X~ = D X D
    X = Xt * (1.0 / d)[:, None] * (1.0 / d)[None, :]
    if not np.all(np.isfinite(X)):
        return RiccatiResult(None, False, "non-finite", min_re, float(rc))
    return RiccatiResult(X, True, "", min_re, float(rc), min_re * hnorm)


def roundoff_bound(
    X: NDArray[np.float64], A: NDArray[np.float64], P: NDArray[np.float64], Q: NDArray[np.float64],
    min_abs_real_abs: float,
) -> float:
    """Estimated absolute round-off of a stabilizing ARE solution computed from the Hamiltonian.

    First-order perturbation of ``X A + A^T X - X P X + Q = 0``: data errors of relative size
    ``eps`` in ``Q``, ``A`` and ``P`` change ``X`` by about
    ``eps (||Q|| + ||A|| (1 + 2 ||X||) + ||P|| ||X||^2) / sep``, where ``sep`` is the
    separation of the closed-loop Lyapunov operator, bounded by ``min |Re lambda(A - P X)|``
    = the smallest ``|Re lambda(H)|`` (Sun 1998; Zhou, Doyle & Glover 1996, Sec. 13.1).  The
    ``||A||`` term is an absolute floor for a solution that is (nearly) zero.  The estimate is
    large exactly when a slow, nearly uncontrollable mode (a near-integrator weight) leaves a
    direction of ``X`` barely determined by the data.

    Parameters
    ----------
    X : ndarray, shape (n, n)
        Computed solution.
    A, P, Q : ndarray, shape (n, n)
        Data of the ARE.
    min_abs_real_abs : float
        Smallest ``|Re lambda(H)|`` (absolute).

    Returns
    -------
    float
        The estimate times ``n`` (``inf`` if ``min_abs_real_abs`` is 0).
    """
    if min_abs_real_abs <= 0.0:
        return math.inf
    n = X.shape[0]
    xn = float(np.linalg.norm(X, 2)) if X.size else 0.0
    an, pn, qn = (float(np.linalg.norm(M, 2)) if M.size else 0.0 for M in (A, P, Q))
    return max(n, 1) * _EPS * (qn + an * (1.0 + 2.0 * xn) + pn * xn * xn) / min_abs_real_abs


def psd_within_roundoff(
    res: RiccatiResult,
    A: NDArray[np.float64],
    P: NDArray[np.float64],
    Q: NDArray[np.float64],
    *,
    scaling: NDArray[np.float64] | None = None,
    safety: float = 10.0,
) -> bool:
    """Return True if an ARE solution is positive semidefinite up to its own round-off.

    Thesis eq. (A.7)-(A.8) require ``X >= 0``.  A fixed threshold on the eigenvalues (absolute,
    or relative to ``||X||``) calls round-off indefiniteness when ``X`` has a direction that the
    data barely determine (a near-integrator weight, states of very different scale), which
    makes the gamma test of App. A non-monotone.  The threshold here is ``safety`` times the
    data-scaled estimate of :func:`roundoff_bound`, evaluated in the state coordinates
    ``x = diag(scaling) x_b`` (a congruence ``X_b = T X T``: same inertia), so that a badly
    scaled realization does not inflate it.  A genuine loss of definiteness in the gamma
    iteration happens through ``X1`` singular, i.e. with a large negative eigenvalue.

    Parameters
    ----------
    res : RiccatiResult
        Result of :func:`care_stabilizing` for ``X A + A^T X - X P X + Q = 0``.
    A, P, Q : ndarray, shape (n, n)
        The data of that equation.
    scaling : ndarray, shape (n,), optional
        Diagonal state scaling ``t`` (e.g. :func:`inferctl.lti.realization.balance_states`);
        default none.
    safety : float
        Multiple of the round-off estimate tolerated below zero.

    Returns
    -------
    bool
        ``res.ok`` and ``lambda_min(T X T) >= -safety * roundoff_bound(T X T, ...)``.
    """
    if res.X is None or not res.ok:
        return False
    if res.X.size == 0:
        return True
    t = np.ones(res.X.shape[0]) if scaling is None else np.asarray(scaling, dtype=float)
    Xb = res.X * t[:, None] * t[None, :]
    Ab = A * (1.0 / t)[:, None] * t[None, :]
    Pb = P * (1.0 / t)[:, None] * (1.0 / t)[None, :]
    Qb = Q * t[:, None] * t[None, :]
    lam_min = float(np.linalg.eigvalsh(0.5 * (Xb + Xb.T))[0])
    return lam_min >= -safety * roundoff_bound(Xb, Ab, Pb, Qb, res.sep)


def _quasi_tri_eigvals(T: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Eigenvalues of a real quasi-upper-triangular Schur factor from its 1x1 and 2x2 blocks."""
    diag = np.diag(T).astype(complex)
    sub = np.diag(T, -1)
    ev = diag.copy()
    idx = np.flatnonzero(sub != 0.0)
    for k in idx:  # one pass over the 2x2 blocks only (at most m/2)
        a, b, c, e = T[k, k], T[k, k + 1], T[k + 1, k], T[k + 1, k + 1]
        tr, det = a + e, a * e - b * c
        disc = np.sqrt(complex(tr * tr / 4 - det))
        ev[k], ev[k + 1] = tr / 2 + disc, tr / 2 - disc
    return ev


def _rcond_from_lu(lu: tuple[NDArray, NDArray], M: NDArray) -> float:
    """Reciprocal 1-norm condition estimate from an LU factorization (LAPACK ``gecon``)."""
    (gecon,) = sla.get_lapack_funcs(("gecon",), (lu[0],))
    anorm = float(np.linalg.norm(M, 1))
    if anorm == 0.0:
        return 0.0
    rc, info = gecon(lu[0], anorm, norm="1")
    return float(rc) if info == 0 else 0.0


def care(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    Q: NDArray[np.float64],
    R: NDArray[np.float64],
    S: NDArray[np.float64] | None = None,
) -> RiccatiResult:
    """Stabilizing solution of ``A^T X + X A - (X B + S) R^{-1} (B^T X + S^T) + Q = 0``.

    ``R`` only needs to be invertible (indefinite allowed).  This is eq. (A.5) with
    ``A -> A - B R^{-1} S^T``, ``P = B R^{-1} B^T``, ``Q -> Q - S R^{-1} S^T``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B : ndarray, shape (n, m)
        Input matrix.
    Q : ndarray, shape (n, n)
        Symmetric state weight.
    R : ndarray, shape (m, m)
        Symmetric invertible input weight.
    S : ndarray, shape (n, m), optional
        Cross weight (default 0).

    Returns
    -------
    RiccatiResult
        Solution and diagnostics (see :func:`care_stabilizing`).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    S = np.zeros((n, m)) if S is None else np.asarray(S, dtype=float)
    RiBt = np.linalg.solve(np.asarray(R, dtype=float), np.hstack([B.T, S.T]))
    RiB, RiS = RiBt[:, :n], RiBt[:, n:]
    return care_stabilizing(A - B @ RiS, B @ RiB, np.asarray(Q, dtype=float) - S @ RiS)
