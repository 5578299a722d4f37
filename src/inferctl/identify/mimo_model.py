"""State-space realization of the fitted MIMO RMFD, its minimality, and the ``K_exp`` guard.

For ``G = N A^{-1}`` with ``A = I phi_nu + sum_{j<nu} A_j phi_j`` (``m x m``, the common-degree
RMFD of :mod:`inferctl.identify.mimo_rational`) and ``N = sum_{j<=nu} N_j phi_j`` in the
orthonormal basis with recurrence ``xi phi_j = sum_{i<=j+1} H[i, j] phi_i``, the block vector
``Psi = [phi_0 I; ...; phi_{nu-1} I]`` (``m nu x m``) satisfies

    xi Psi = (H_nu^T kron I) Psi + h (e_nu kron I) phi_nu,     phi_nu I = A - Abar Psi,

(``H_nu`` the leading ``nu x nu`` block of ``H``, ``h = H[nu, nu-1]``, ``Abar = [A_0 .. A_{nu-1}]``),
hence ``Psi A^{-1} = (xi I - A_s)^{-1} B_s`` with

    A_s = H_nu^T kron I - h (e_nu kron I) Abar,   B_s = h (e_nu kron I),
    C_s = Nbar - N_nu Abar,                        D_s = N_nu,

the block version of the comrade realization of :meth:`~inferctl.identify.basis.
OrthonormalBasis.realize` (``m = 1``: the same matrices).  Its order is ``m nu = deg det A``;
``(A_s, B_s)`` is controllable (``Psi`` contains ``phi_0 I``), and it is observable, hence
minimal, exactly when ``N`` and ``A`` are right coprime: :func:`observability_margin` reports the
PBH test ``min_lambda sigma_min([lambda I - A_s; C_s])`` over the eigenvalues of ``A_s``.
"""

from __future__ import annotations

from collections.abc import Callable

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.model import feedback_stable, feedback_state_matrix
from inferctl.lti.timebase import Discrete, TimeBase

__all__ = ["closed_loop_matrix", "mimo_guard", "observability_margin", "realize_rmfd"]


def realize_rmfd(basis: OrthonormalBasis, theta: NDArray, n_num: int
                 ) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Block-comrade realization of ``[C; B] A^{-1}`` (module docstring).

    Parameters
    ----------
    basis : OrthonormalBasis
        Basis of degree ``nu``.
    theta : ndarray, shape (nu + 1, n_num + m, m)
        Coefficients of ``[C; B; A]``; the ``A``-block of ``theta[nu]`` must be invertible
        (it is ``I`` for the fit; another value is normalized away).
    n_num : int
        Rows of ``[C; B]``.

    Returns
    -------
    A, B, C, D : ndarray
        Shapes ``(m nu, m nu)``, ``(m nu, m)``, ``(n_num, m nu)``, ``(n_num, m)``, in the grid
        variable (``z`` discrete, ``s`` continuous).
    """
    nu = basis.degree
    m = theta.shape[2]
    T = theta @ np.linalg.inv(theta[nu, n_num:, :])
    Abar = np.concatenate([T[j, n_num:, :] for j in range(nu)], axis=1)   # m x m nu
    Nbar = np.concatenate([T[j, :n_num, :] for j in range(nu)], axis=1)   # n_num x m nu
    Nnu = T[nu, :n_num, :]
    H = basis.hessenberg
    h = H[nu, nu - 1]
    E = np.zeros((m * nu, m))
    E[-m:, :] = np.eye(m)
    A = np.kron(H[:nu, :nu].T, np.eye(m)) - h * E @ Abar
    return A, h * E, Nbar - Nnu @ Abar, Nnu.copy()


def observability_margin(A: NDArray, C: NDArray) -> float:
    """PBH observability margin ``min_lambda sigma_min([lambda I - A; C]) / max(1, ||[A; C]||)``.

    Parameters
    ----------
    A, C : ndarray
        State and output matrices.

    Returns
    -------
    float
        0 for an unobservable mode; relative to the size of ``[A; C]``.
    """
    n = A.shape[0]
    scale = max(1.0, float(np.linalg.norm(np.vstack([A, C]), 2)))
    out = np.inf
    for lam in np.linalg.eigvals(A):
        M = np.vstack([lam * np.eye(n) - A, C])
        out = min(out, float(np.linalg.svd(M, compute_uv=False)[-1]))
    return out / scale


def closed_loop_matrix(A: NDArray, B: NDArray, Cy: NDArray, Dy: NDArray, K: control.StateSpace
                       ) -> NDArray | None:
    """State matrix of ``u = -K y`` around ``(A, B, Cy, Dy)`` (``None`` if ill-posed).

    Parameters
    ----------
    A, B, Cy, Dy : ndarray
        The plant from ``u`` to the measured ``y``.
    K : control.StateSpace
        ``m x p`` controller.

    Returns
    -------
    ndarray or None
    """
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (K.A, K.B, K.C, K.D))
    Ak = Ak.reshape(Ak.shape[0], -1) if Ak.size else np.zeros((0, 0))
    nk = Ak.shape[0]
    Bk = Bk.reshape(nk, -1) if nk else np.zeros((0, Dk.shape[1]))
    Ck = Ck.reshape(Dk.shape[0], nk) if nk else np.zeros((Dk.shape[0], 0))
    return feedback_state_matrix(A, B, Cy, Dy, Ak, Bk, Ck, Dk)


def mimo_guard(K: control.LTI, n_num: int, n_y: int, tb: TimeBase
               ) -> Callable[[OrthonormalBasis, NDArray], bool]:
    """Admissibility guard: ``u = -K y`` stabilizes the realized candidate (margin 1e-9).

    Parameters
    ----------
    K : control.LTI
        ``m x p`` experimental controller.
    n_num : int
        Rows of ``[C; B]`` (``z`` then ``y``).
    n_y : int
        Measured outputs (the last ``n_y`` of them).
    tb : TimeBase
        Time base of the grid.

    Returns
    -------
    callable
        ``ok(basis, theta) -> bool``.
    """
    Ks = control.ss(K)
    discrete = isinstance(tb, Discrete)

    def ok(basis: OrthonormalBasis, theta: NDArray) -> bool:
        try:
            A, B, C, D = realize_rmfd(basis, theta, n_num)
        except np.linalg.LinAlgError:
            return False
        return feedback_stable(closed_loop_matrix(A, B, C[n_num - n_y :], D[n_num - n_y :], Ks),
                               discrete)

    return ok
