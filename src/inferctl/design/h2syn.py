"""H2-optimal output-feedback synthesis for a generalized plant (continuous time).

For ``P = [A | B1 B2; C1 | D11 D12; C2 | D21 D22]`` (thesis eq. (A.2)) the controller that
minimizes ``||F_l(P, K)||_2`` is the observer-based controller of two decoupled Riccati equations
(Doyle, Glover, Khargonekar & Francis 1989; Zhou, Doyle & Glover 1996, Thm 14.7, here with general
``R1 = D12^T D12 > 0``, ``R2 = D21 D21^T > 0`` and cross terms):

    control ARE:  A^T X + X A - (X B2 + C1^T D12) R1^{-1} (B2^T X + D12^T C1) + C1^T C1 = 0,
    filter ARE:   A Y + Y A^T - (Y C2^T + B1 D21^T) R2^{-1} (C2 Y + D21 B1^T) + B1 B1^T = 0,

    F = -R1^{-1} (B2^T X + D12^T C1),   L = -(Y C2^T + B1 D21^T) R2^{-1},
    K0 = [A + B2 F + L C2 | -L; F | 0],
    ||F_l(P, K0)||_2^2 = trace(B1^T X B1) + trace(R1 F Y F^T).

``D22 != 0`` is handled by the loop shift ``K = K0 (I + D22 K0)^{-1}``.  The Riccati equations are
solved with :func:`inferctl.lti.riccati.care` (no slycot).  ``u = K y``: the sign is inside ``P``
as for :func:`inferctl.design.hinfsyn.hinfsyn`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.errors import AssumptionError, DataError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import h2_norm
from inferctl.lti.riccati import care
from inferctl.lti.timebase import Discrete

__all__ = ["H2SynthesisResult", "h2syn"]

Array = NDArray[np.float64]

_RANK_RTOL = 1e-10
_PBH_RTOL = 1e-10
_AXIS_RTOL = 1e-9


@dataclass(frozen=True)
class H2SynthesisResult:
    """Result of :func:`h2syn`.

    Attributes
    ----------
    controller : control.StateSpace
        H2-optimal controller for ``u = K y`` (strictly proper, as many states as ``P``).
    gamma : float
        Optimal ``||F_l(P, K)||_2`` from the Riccati solutions (units of ``z`` per unit
        white-noise intensity of ``w``).
    closed_loop_norm : float
        ``||F_l(P, K)||_2`` recomputed from the closed loop (Gramian).
    closed_loop_poles : ndarray of complex
        Poles of the closed loop (rad/s).
    X, Y : ndarray
        Stabilizing solutions of the control and filter Riccati equations.
    """

    controller: control.StateSpace
    gamma: float
    closed_loop_norm: float
    closed_loop_poles: NDArray[np.complex128]
    X: Array
    Y: Array


def _full_rank(M: Array, rows: bool) -> bool:
    s = np.linalg.svd(M, compute_uv=False)
    need = M.shape[0] if rows else M.shape[1]
    return bool(s.size >= need > 0 and s[need - 1] > _RANK_RTOL * max(s[0], 1e-300))


def _check(A: Array, B1: Array, B2: Array, C1: Array, C2: Array, D11: Array, D12: Array,
           D21: Array) -> None:
    """Raise :class:`AssumptionError` naming the first violated H2 assumption."""
    if np.any(D11 != 0):
        raise AssumptionError("D11 = 0", "D11 (w -> z) must be zero: with a direct feedthrough the "
                              "closed loop is not strictly proper and its H2 norm is infinite")
    if not _full_rank(D12, rows=False):
        raise AssumptionError("rank D12", f"D12 ({D12.shape[0]}x{D12.shape[1]}) must have full column "
                              "rank: every control must be penalized directly in z")
    if not _full_rank(D21, rows=True):
        raise AssumptionError("rank D21", f"D21 ({D21.shape[0]}x{D21.shape[1]}) must have full row "
                              "rank: every measurement needs direct noise from w")
    if A.shape[0] == 0:
        return
    lam, wl, vr = scipy.linalg.eig(A, left=True, right=True)
    nb = max(float(np.linalg.norm(B2)), 1e-300)
    nc = max(float(np.linalg.norm(C2)), 1e-300)
    for k in np.flatnonzero(lam.real >= -_AXIS_RTOL * np.maximum(1.0, np.abs(lam))):
        if np.linalg.norm(wl[:, k].conj() @ B2) <= _PBH_RTOL * nb * np.linalg.norm(wl[:, k]):
            raise AssumptionError("stabilizable", f"(A, B2) is not stabilizable: mode {lam[k]:.6g} "
                                  "is not reachable from u")
        if np.linalg.norm(C2 @ vr[:, k]) <= _PBH_RTOL * nc * np.linalg.norm(vr[:, k]):
            raise AssumptionError("detectable", f"(C2, A) is not detectable: mode {lam[k]:.6g} is "
                                  "not seen by y")


def _riccati(A: Array, B: Array, Q: Array, R: Array, S: Array, which: str) -> Array:
    res = care(A, B, Q, R, S)
    if not res.ok or res.X is None:
        cond = "imaginary-axis zeros P12" if which == "control" else "imaginary-axis zeros P21"
        block = "P12 (u -> z)" if which == "control" else "P21 (w -> y)"
        raise AssumptionError(cond, f"the {which} Riccati equation has no stabilizing solution "
                              f"({res.reason}): {block} has a zero on the imaginary axis")
    return res.X


def h2syn(P: GeneralizedPlant) -> H2SynthesisResult:
    """H2-optimal controller of a continuous-time generalized plant (two Riccati equations).

    Parameters
    ----------
    P : GeneralizedPlant
        Plant ``[w; u] -> [z; y]`` (eq. (A.2)), continuous time, with ``D11 = 0``.

    Returns
    -------
    H2SynthesisResult
        Controller for ``u = K y``, optimal H2 norm, recomputed closed-loop norm and poles,
        Riccati solutions.

    Raises
    ------
    DataError
        If ``P`` is discrete-time (the bilinear map does not preserve H2 norms) or not finite.
    AssumptionError
        Violated assumption: ``"D11 = 0"``, ``"rank D12"``, ``"rank D21"``, ``"stabilizable"``,
        ``"detectable"``, ``"imaginary-axis zeros P12"``, ``"imaginary-axis zeros P21"``.

    Examples
    --------
    >>> import control
    >>> from inferctl.lti.genplant import GeneralizedPlant
    >>> # x' = -x + w + u, z = x + u, y = x + w (python-control's h2syn test plant)
    >>> P = GeneralizedPlant(control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]]), n_u=1, n_y=1)
    >>> r = h2syn(P)
    >>> K = r.controller                    # K = -1 / (s + 3)
    >>> [round(float(M[0, 0]), 10) for M in (K.A, K.B, K.C)]
    [-3.0, 1.0, -1.0]
    >>> round(r.gamma, 12)                  # the closed loop is identically zero
    0.0
    """
    if isinstance(P.timebase, Discrete):
        raise DataError("h2syn: continuous-time plants only (the bilinear map preserves H-infinity "
                        "but not H2 norms); synthesize on a continuous model and discretize K")
    A, B1, B2, C1, C2, D11, D12, D21, D22 = (np.asarray(M, dtype=float) for M in P.blocks())
    if not all(np.all(np.isfinite(M)) for M in (A, B1, B2, C1, C2, D11, D12, D21, D22)):
        raise DataError("generalized plant matrices contain NaN or inf")
    _check(A, B1, B2, C1, C2, D11, D12, D21)
    R1, R2 = D12.T @ D12, D21 @ D21.T
    X = _riccati(A, B2, C1.T @ C1, R1, C1.T @ D12, "control")
    Y = _riccati(A.T, C2.T, B1 @ B1.T, R2, B1 @ D21.T, "filter")
    F = -np.linalg.solve(R1, B2.T @ X + D12.T @ C1)
    L = -np.linalg.solve(R2, C2 @ Y + D21 @ B1.T).T
    Ak = A + B2 @ F + L @ C2 + L @ D22 @ F  # loop shift: K = K0 (I + D22 K0)^{-1}
    Bk, Ck = -L, F
    K = control.ss(Ak, Bk, Ck, np.zeros((F.shape[0], C2.shape[0])))
    gamma2 = float(np.trace(B1.T @ X @ B1) + np.trace(R1 @ F @ Y @ F.T))
    # closed loop F_l(P, K) with the strictly proper K: y = C2 x + D21 w + D22 Ck xk
    Acl = np.block([[A, B2 @ Ck], [Bk @ C2, Ak + Bk @ D22 @ Ck]])
    Bcl = np.vstack([B1, Bk @ D21])
    Ccl = np.hstack([C1, D12 @ Ck])
    cl = control.ss(Acl, Bcl, Ccl, D11)
    return H2SynthesisResult(K, math.sqrt(max(gamma2, 0.0)), h2_norm(cl), np.linalg.eigvals(Acl), X, Y)
