"""The Riccati core of the coprime factorizations (filter ARE (2)/(3) of :mod:`inferctl.lti.coprime`).

One spectral-factorization Riccati equation serves every factorization of
:mod:`inferctl.lti.coprime`: the Kalman-filter ARE of ``x' = A x + Bw w, y = C x + Dw w`` with
unit-intensity noise (continuous eq. (2), discrete eq. (3) of that module's notes), solved with
scipy, diagnosed by PBH tests when it has no stabilizing solution, and refined by Newton
(Kleinman / Hewer) steps.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.errors import AssumptionError
from inferctl.lti.ssops import sym_sqrt
from inferctl.lti.stability import stability_of_matrix
from inferctl.lti.timebase import Continuous, Discrete, TimeBase

__all__ = ["filter_riccati", "state_feedback", "sym_sqrt_or_raise"]

Array = NDArray[np.float64]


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
    accuracy; the second attempt uses ``balanced=False``, the third the real Schur coordinates
    of ``A``.  Bounded: three attempts.
    """
    solve = scipy.linalg.solve_discrete_are if isinstance(tb, Discrete) else scipy.linalg.solve_continuous_are
    try:
        return solve(A.T, C.T, Q, R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        pass
    try:
        return solve(A.T, C.T, Q, R, s=S, balanced=False)
    except (np.linalg.LinAlgError, ValueError):
        pass
    # third and last attempt: the same equation in the real Schur coordinates of A (an
    # orthogonal change of state, x = U x'), whose quasi-triangular A the ordered QZ reorders
    # where the companion form failed; Y = U Y' U^T is the same stabilizing solution
    T, U = scipy.linalg.schur(A, output="real")
    Yp = solve(T.T, (C @ U).T, U.T @ Q @ U, R, s=U.T @ S)
    return U @ Yp @ U.T


def filter_riccati(
    A: Array, Bw: Array, C: Array, Dw: Array, tb: TimeBase, *, dual: bool = False
) -> tuple[Array, Array, Array]:
    """Solve the filter ARE (2)/(3) of :mod:`inferctl.lti.coprime`; return ``(Y, L, Z)``.

    Noise ``w`` enters as ``x' = A x + Bw w``, ``y = C x + Dw w``.  The result makes
    ``Z [A + L C | Bw + L Dw; C | Dw]`` co-inner and ``A + L C`` stable.

    Parameters
    ----------
    A, Bw, C, Dw : ndarray
        Realization of the noise-to-measurement map.
    tb : Continuous or Discrete
        Time base (continuous ARE (2) or discrete ARE (3)).
    dual : bool
        The data are the transposed (state-feedback) problem: swap the assumption labels.

    Returns
    -------
    tuple of ndarray
        ``(Y, L, Z)``: stabilizing solution, output injection and output scaling.

    Raises
    ------
    AssumptionError
        ``"rank D"``, ``"stabilizable"``, ``"detectable"`` or ``"imaginary-axis zeros"``.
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
    """Return ``(X^{1/2}, X^{-1/2})``; raise ``AssumptionError("rank D")`` if ``X`` is singular.

    Parameters
    ----------
    X : ndarray
        Symmetric matrix ``D D^T (+ C Y C^T)``.

    Returns
    -------
    tuple of ndarray
        Square root and inverse square root.

    Raises
    ------
    AssumptionError
        ``"rank D"`` if ``X`` is not positive definite.
    """
    try:
        return sym_sqrt(X)
    except AssumptionError as exc:
        raise AssumptionError(
            "rank D",
            f"D D^T (+ C Y C^T) is singular (eigenvalues {np.linalg.eigvalsh(X)}); the row of "
            "transfer functions has no co-inner numerator with a proper denominator",
        ) from exc


def state_feedback(A: Array, B: Array, C: Array, D: Array, tb: TimeBase) -> Array:
    """Return the LQR gain ``F`` of ``||C x + D u||^2 + ||u||^2`` (``A + B F`` stable).

    Computed via the dual filter ARE (:func:`filter_riccati` on the transposed data).

    Parameters
    ----------
    A, B, C, D : ndarray
        Realization.
    tb : Continuous or Discrete
        Time base.

    Returns
    -------
    ndarray
        ``F`` (``m x n``).
    """
    m = B.shape[1]
    Cz = np.vstack([C, np.zeros((m, A.shape[0]))])
    Dz = np.vstack([D, np.eye(m)])
    _, Lt, _ = filter_riccati(A.T, Cz.T, B.T, Dz.T, tb, dual=True)
    return Lt.T
