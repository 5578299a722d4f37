"""``K_s = W1^{-1} K`` in state space, for a high-order controller ``K = W1 K_s`` (issue 21).

:func:`inferctl.design.problems.shaped_controller` cancels ``W1`` in transfer-function form,
which is exact for a low-order ``K`` (eq. 4.19's ``K_exp``) but loses every digit for the
30-40 states of a D-K controller (polynomial coefficients of that degree).  When the controller
in the loop of an experiment is a designed one (the iteration of Sec. 4.1), this module forms
the series ``W1^{-1} K`` in state space and removes the cancelled modes by deflation:

* each pole ``p`` of ``W1`` is a pole of ``K`` and a zero of ``W1^{-1}``: in the series
  ``K -> W1^{-1}`` it is an unobservable mode (``[A - p I; C] v = 0``);
* each zero ``q`` of ``W1`` is a zero of ``K`` and a pole of ``W1^{-1}``: an uncontrollable mode
  (``w^T [A - q I, B] = 0``).

Each mode is removed by an orthogonal change of coordinates whose first columns span its
(right or left) null vector (the real and imaginary parts for a complex pair), then dropping
those states: exact for an exact cancellation, and within the null vector's residual otherwise
(the caller checks the result against ``K / W1`` on a grid).  A continuous ``K`` is mapped to
discrete time by the bilinear map (a bijection of rational functions, :mod:`inferctl.lti.bilinear`,
which makes a strictly proper ``W1`` biproper), stripped there and mapped back.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.lti.bilinear import c2d_matrices, d2c_matrices
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["strip_weight"]

Mats = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _deflate(A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64],
             lam: complex) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Remove the unobservable mode of ``(A, C)`` nearest ``lam`` (and its conjugate)."""
    n = A.shape[0]
    M = np.vstack([A - lam * np.eye(n), C]).astype(complex)
    v = np.linalg.svd(M)[2][-1].conj()
    V = (v.real[:, None] if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam))
         else np.column_stack([v.real, v.imag]))
    Q = np.linalg.qr(V, mode="complete")[0]
    r = V.shape[1]
    At, Bt, Ct = Q.T @ A @ Q, Q.T @ B, C @ Q
    return At[r:, r:], Bt[r:], Ct[:, r:]


def _strip_discrete(K: Mats, W: Mats) -> Mats:
    """``W^{-1} K`` for a discrete SISO biproper ``W`` whose poles and zeros ``K`` contains."""
    Ak, Bk, Ck, Dk = K
    Aw, Bw, Cw, Dw = W
    di = 1.0 / float(Dw[0, 0])
    Ai, Bi, Ci, Di = Aw - Bw @ Cw * di, Bw * di, -Cw * di, np.array([[di]])
    nk, ni = Ak.shape[0], Ai.shape[0]
    A = np.block([[Ak, np.zeros((nk, ni))], [Bi @ Ck, Ai]])
    B = np.vstack([Bk, Bi @ Dk])
    C = np.hstack([Di @ Ck, Ci])
    D = Di @ Dk
    poles = np.linalg.eigvals(Aw) if Aw.size else np.array([])
    zeros = np.linalg.eigvals(Ai) if Ai.size else np.array([])
    for group, dual in ((poles, False), (zeros, True)):
        done: list[complex] = []
        for lam in group:
            if lam.imag < -1e-12 * max(1.0, abs(lam)) and any(abs(lam.conjugate() - d) < 1e-9
                                                              for d in done):
                continue  # removed with its conjugate
            if dual:  # uncontrollable mode: deflate the dual system
                At, Bt, Ct = _deflate(A.T, C.T, B.T, complex(lam))
                A, B, C = At.T, Ct.T, Bt.T
            else:
                A, B, C = _deflate(A, B, C, complex(lam))
            done.append(complex(lam))
    return A, B, C, D


def strip_weight(K: control.StateSpace, W1: control.StateSpace) -> control.StateSpace:
    """Return ``W1^{-1} K`` with the modes of ``W1`` cancelled (``K = W1 K_s``), in state space.

    Parameters
    ----------
    K : control.StateSpace
        Controller with ``W1`` as a factor (SISO or 1x2), continuous or discrete.
    W1 : control.StateSpace
        SISO weight in the time base of ``K`` (continuous: proper; discrete: biproper).

    Returns
    -------
    control.StateSpace
        ``K_s`` in the time base of ``K``; not checked here (the caller compares it with
        ``K / W1`` on a grid).

    Examples
    --------
    >>> import control, numpy as np
    >>> W1 = control.ss(control.tf([1.0, 0.5], [1.0, -1.0], 1e-3))      # integrator
    >>> Ks = control.ss(control.tf([2.0], [1.0, -0.3], 1e-3))
    >>> got = strip_weight(control.series(Ks, W1), W1)
    >>> got.nstates, bool(np.isclose(complex(got(0.5j)), complex(Ks(0.5j))))
    (1, True)
    """
    tb = timebase_of(K)
    k = ss_data(K)
    w = ss_data(W1)
    if isinstance(tb, Discrete):
        A, B, C, D = _strip_discrete(k, w)
        return control.ss(A, B, C, D, tb.ts_s)
    # any a > 0 not an eigenvalue of A: the bilinear map is a bijection of rational functions;
    # a beyond the spectral radius keeps (aI - A) well conditioned for a stable or marginal K
    a = 1.3 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(k[0]))))) if k[0].size else 1.0
    kd, wd = c2d_matrices(*k, a), c2d_matrices(*w, a)
    A, B, C, D = d2c_matrices(*_strip_discrete(kd, wd), a)
    return control.ss(A, B, C, D)
