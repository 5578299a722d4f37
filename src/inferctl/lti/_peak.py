"""Frequency-response peak search used by the H-infinity and L-infinity norms.

The steps of the level-set algorithm in :mod:`inferctl.lti.linf`: a balanced model with a modal
evaluator of ``sigma_max(G(j omega))`` (O(n m p) per frequency), candidate frequencies from the
poles, a vectorized local refinement of the best candidates (zooming grids), and the exact
(LU) evaluation used for every value that is reported.  See ``docs/norms.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["Model", "candidates", "prepare", "refine", "sigma_exact", "sigma_modal"]

Array = NDArray[np.float64]

#: condition number of the eigenvector matrix above which the modal evaluator is not trusted
_MODAL_COND_MAX = 1e6
#: number of candidates that are refined locally
_N_REFINE = 8
#: points per zoom round (odd: the centre is kept)
_ZOOM_POINTS = 17
#: relative half-width (in log-frequency) at which the zoom stops
_ZOOM_STOP = 1e-11
_ZOOM_ROUNDS = 40


@dataclass(frozen=True)
class Model:
    """Balanced continuous-time realization with its poles and modal residues.

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices after diagonal state scaling (``G`` unchanged).
    poles : ndarray of complex
        Eigenvalues of ``A`` (rad/s).
    residues : ndarray of complex, shape (n, p*m) or None
        ``K[k] = (C v_k)(w_k^T B)`` flattened, or ``None`` if the eigenvectors are too ill
        conditioned for a modal evaluation (then every evaluation is exact).
    """

    A: Array
    B: Array
    C: Array
    D: Array
    poles: NDArray[np.complex128]
    residues: NDArray[np.complex128] | None


def prepare(A: Array, B: Array, C: Array, D: Array) -> Model:
    """Balance the state coordinates (``scipy.linalg.matrix_balance``) and diagonalize ``A``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Continuous-time state-space matrices.

    Returns
    -------
    Model
        The balanced realization with poles and (if well conditioned) modal residues.
    """
    n = A.shape[0]
    if n == 0:
        return Model(A, B, C, D, np.zeros(0, dtype=complex), np.zeros((0, D.size), dtype=complex))
    Ab, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Bb, Cb = B / s[:, None], C * s[None, :]
    nb, nc = float(np.linalg.norm(Bb)), float(np.linalg.norm(Cb))
    if nb > 0 and nc > 0:  # equal weight of B B^T and C^T C in the Hamiltonian
        beta = np.sqrt(nc / nb)
        Bb, Cb = Bb * beta, Cb / beta
    lam, V = np.linalg.eig(Ab)
    residues = None
    lu = scipy.linalg.lu_factor(V, check_finite=False)
    rcond = _rcond(lu, V)
    if rcond > 1.0 / _MODAL_COND_MAX:
        WB = scipy.linalg.lu_solve(lu, Bb.astype(complex), check_finite=False)
        CV = Cb @ V
        residues = (CV.T[:, :, None] * WB[:, None, :]).reshape(n, -1)
    return Model(Ab, Bb, Cb, D, lam, residues)


def _rcond(lu: tuple[NDArray, NDArray], M: NDArray) -> float:
    gecon = scipy.linalg.lapack.get_lapack_funcs("gecon", (lu[0],))
    rc, info = gecon(lu[0], float(np.max(np.sum(np.abs(M), axis=0))), norm="1")
    return float(rc) if info == 0 else 0.0


def _smax(G: NDArray[np.complex128]) -> Array:
    """Largest singular value of each matrix in a stack ``(k, p, m)``."""
    k, p, m = G.shape
    if p == 1 or m == 1:
        return np.sqrt(np.sum(G.real**2 + G.imag**2, axis=(1, 2)))
    if min(p, m) == 2:  # closed form: largest eigenvalue of the 2 x 2 Gram matrix
        X = G if m == 2 else np.conj(np.swapaxes(G, 1, 2))
        a = np.sum(np.abs(X[:, :, 0]) ** 2, axis=1)
        d = np.sum(np.abs(X[:, :, 1]) ** 2, axis=1)
        b = np.sum(np.conj(X[:, :, 0]) * X[:, :, 1], axis=1)
        h = 0.5 * (a - d)
        return np.sqrt(0.5 * (a + d) + np.sqrt(h * h + np.abs(b) ** 2))
    return np.asarray(np.linalg.svd(G, compute_uv=False)[:, 0], dtype=float)


def sigma_modal(mod: Model, omega: Array) -> Array:
    """``sigma_max(G(j omega))`` from the modal residues (exact evaluation if none)."""
    if mod.residues is None:
        return sigma_exact(mod, omega)
    p, m = mod.D.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 1.0 / (1j * omega.reshape(-1)[:, None] - mod.poles[None, :])
    G = (r @ mod.residues).reshape(-1, p, m) + mod.D
    return _smax(G)


def sigma_exact(mod: Model, omega: Array) -> Array:
    """``sigma_max(G(j omega))`` by batched LU solves of ``(j omega I - A) X = B``."""
    w = np.asarray(omega, dtype=float).reshape(-1)
    n = mod.A.shape[0]
    if n == 0:
        return _smax(np.broadcast_to(mod.D.astype(complex), (w.size, *mod.D.shape)))
    lhs = 1j * w[:, None, None] * np.eye(n) - mod.A
    X = np.linalg.solve(lhs, np.broadcast_to(mod.B.astype(complex), (w.size, *mod.B.shape)))
    return _smax(mod.C @ X + mod.D)


def candidates(mod: Model) -> tuple[Array, Array]:
    """Candidate peak frequencies (rad/s) from the poles, with a relative search half-width each.

    Every pole ``lambda`` with damping ``zeta = |Re lambda| / |lambda|`` contributes the
    second-order resonance ``|lambda| sqrt(1 - 2 zeta^2)``, ``|Im lambda|`` and ``|lambda|``;
    ``0`` is always a candidate.  The half-width (in ``log omega``) is ``4 zeta``, clipped to
    ``[1e-9, 0.7]``: a few bandwidths of the mode.
    """
    lam = mod.poles
    mag = np.abs(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(mag > 0, np.abs(lam.real) / np.where(mag > 0, mag, 1.0), 1.0)
    res = mag * np.sqrt(np.clip(1.0 - 2.0 * zeta**2, 0.0, None))
    w = np.concatenate([[0.0], res, np.abs(lam.imag), mag])
    h = np.concatenate([[0.0], 4 * zeta, 4 * zeta, 4 * zeta])
    keep = w >= 0
    w, h = w[keep], np.clip(h[keep], 1e-9, 0.7)
    w_u, idx = np.unique(w, return_index=True)
    return w_u, h[idx]


def refine(mod: Model, w0: Array, h0: Array, sig0: Array) -> tuple[float, float]:
    """Local maximization of ``sigma_max`` around the ``_N_REFINE`` best candidates.

    Parameters
    ----------
    mod : Model
        Balanced model.
    w0 : ndarray
        Candidate frequencies in rad/s (``0`` is kept as is: ``sigma_max`` is even in omega).
    h0 : ndarray
        Initial half-widths in ``log omega``.
    sig0 : ndarray
        ``sigma_max`` at ``w0``.

    Returns
    -------
    tuple of float
        ``(omega_rad_s, sigma)`` of the best point found (modal values).
    """
    order = np.argsort(-sig0, kind="stable")[:_N_REFINE]
    best = int(order[0])
    w_best, s_best = float(w0[best]), float(sig0[best])
    sel = order[w0[order] > 0]
    if sel.size == 0:
        return w_best, s_best
    c, h, s_c = w0[sel].astype(float), h0[sel].astype(float), sig0[sel].astype(float)
    t = np.linspace(-1.0, 1.0, _ZOOM_POINTS)
    mid = _ZOOM_POINTS // 2
    for _ in range(_ZOOM_ROUNDS):  # bounded zoom
        active = h > _ZOOM_STOP
        if not np.any(active):
            break
        ca, ha = c[active], h[active]
        W = ca[:, None] * np.exp(ha[:, None] * t[None, :])
        S = sigma_modal(mod, W.reshape(-1)).reshape(W.shape)
        S[:, mid] = np.maximum(S[:, mid], s_c[active])  # never lose the current best
        i = np.argmax(S, axis=1)
        rows = np.arange(ca.size)
        edge = (i == 0) | (i == _ZOOM_POINTS - 1)
        c[active] = W[rows, i]
        s_c[active] = S[rows, i]
        h[active] = np.where(edge, ha, ha * (2.0 / (_ZOOM_POINTS - 1)))
    k = int(np.argmax(s_c))
    if s_c[k] > s_best:
        w_best, s_best = float(c[k]), float(s_c[k])
    return w_best, s_best
