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
#: largest estimated relative rounding error of the modal evaluator that is accepted
_MODAL_RTOL = 1e-9
#: number of candidates that are refined locally
_N_REFINE = 5
#: points per zoom round (odd: the centre is kept)
_ZOOM_POINTS = 17
#: the zoom stops when its half-width (in log omega) is below this fraction of the initial one,
#: or below ``_ZOOM_FLOOR``; two parabolic steps follow (docs/norms.md, "peak refinement")
_ZOOM_SHRINK = 1e-4
_ZOOM_FLOOR = 1e-13
_ZOOM_ROUNDS = 40
#: largest half-width (in log omega) of a zoom that has hit its edge
_ZOOM_MAX_WIDTH = 4.0


@dataclass(frozen=True)
class Model:
    """Continuous-time realization, its balanced copy, poles and modal residues.

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices after diagonal state scaling and a scalar ``B``/``C`` scaling
        (``G`` unchanged); used for the Hamiltonian.
    raw : tuple of ndarray
        The original ``(A, B, C)``; used for the exact evaluations (as given, no rounding
        from the scaling).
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
    raw: tuple[Array, Array, Array]
    poles: NDArray[np.complex128]
    residues: NDArray[np.complex128] | None


def prepare(A: Array, B: Array, C: Array, D: Array) -> Model:
    """Balance the state coordinates (``scipy.linalg.matrix_balance``), diagonalize ``A``.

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
        return Model(A, B, C, D, (A, B, C), np.zeros(0, dtype=complex), np.zeros((0, D.size), dtype=complex))
    Ab, (s, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    Bb, Cb = B / s[:, None], C * s[None, :]
    nb, nc = float(np.linalg.norm(Bb)), float(np.linalg.norm(Cb))
    if nb > 0 and nc > 0:  # equal weight of B B^T and C^T C in the Hamiltonian
        beta = np.sqrt(nc / nb)
        Bb, Cb = Bb * beta, Cb / beta
    lam, V = np.linalg.eig(A)
    residues = None
    lu = scipy.linalg.lu_factor(V, check_finite=False)
    rcond = _rcond(lu, V)
    if rcond > 1.0 / _MODAL_COND_MAX:
        WB = scipy.linalg.lu_solve(lu, B.astype(complex), check_finite=False)
        CV = C @ V
        residues = (CV.T[:, :, None] * WB[:, None, :]).reshape(n, -1)
        if not _modal_accurate(lam, residues, D, rcond):
            residues = None
    return Model(Ab, Bb, Cb, D, (A, B, C), lam, residues)


def _modal_accurate(lam: NDArray[np.complex128], K: NDArray[np.complex128], D: Array, rcond: float) -> bool:
    """Return True if the modal sum has no damaging cancellation at the poles' frequencies.

    The rounding error of ``sum_k K_k / (j omega - lambda_k)`` is about
    ``eps cond(V) sum_k |K_k| / |j omega - lambda_k|``; the evaluator is trusted if that is below
    ``_MODAL_RTOL`` times the value at every candidate frequency ``|lambda_k|``, ``|Im lambda_k|``, 0
    (stiff systems with huge residues that cancel fail this and are evaluated exactly).
    """
    w = np.unique(np.concatenate([[0.0], np.abs(lam), np.abs(lam.imag)]))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r = 1.0 / (1j * w[:, None] - lam[None, :])
        G = r @ K + D.reshape(1, -1)
        amp = np.abs(r) @ np.abs(K).max(axis=1)
        scale = np.maximum(np.abs(G).max(axis=1), 1e-300)
        err = np.finfo(float).eps * amp / (rcond * scale)
    return bool(np.all(np.isfinite(err)) and np.max(err) < _MODAL_RTOL)


def _rcond(lu: tuple[NDArray, NDArray], M: NDArray) -> float:
    gecon = scipy.linalg.lapack.get_lapack_funcs("gecon", (lu[0],))
    rc, info = gecon(lu[0], float(np.max(np.sum(np.abs(M), axis=0))), norm="1")
    return float(rc) if info == 0 else 0.0


def _smax(G: NDArray[np.complex128]) -> Array:
    """Largest singular value of each matrix in a stack ``(k, p, m)``."""
    _, p, m = G.shape
    if p == 1 or m == 1:
        return np.sqrt(np.sum(G.real**2 + G.imag**2, axis=(1, 2)))
    if min(p, m) == 2:  # closed form: largest eigenvalue of the 2 x 2 Gram matrix
        X = G if m == 2 else np.conj(np.swapaxes(G, 1, 2))
        a = np.sum(np.abs(X[:, :, 0]) ** 2, axis=1)
        d = np.sum(np.abs(X[:, :, 1]) ** 2, axis=1)
        b = np.sum(np.conj(X[:, :, 0]) * X[:, :, 1], axis=1)
        h = 0.5 * (a - d)
        return np.sqrt(0.5 * (a + d) + np.sqrt(h * h + np.abs(b) ** 2))
    X = G if m <= p else np.conj(np.swapaxes(G, 1, 2))  # Gram matrix on the smaller side
    gram = np.conj(np.swapaxes(X, 1, 2)) @ X
    return np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, -1], 0.0))


def sigma_modal(mod: Model, omega: Array) -> Array:
    """Largest singular value of ``G(j omega)`` from the modal residues.

    Parameters
    ----------
    mod : Model
        Prepared model.
    omega : ndarray
        Frequencies in rad/s.

    Returns
    -------
    ndarray
        ``sigma_max`` per frequency (exact evaluation if the model has no trusted residues).
    """
    if mod.residues is None:
        return sigma_exact(mod, omega)
    p, m = mod.D.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 1.0 / (1j * omega.reshape(-1)[:, None] - mod.poles[None, :])
    G = (r @ mod.residues).reshape(-1, p, m) + mod.D
    return _smax(G)


def sigma_exact(mod: Model, omega: Array) -> Array:
    """Largest singular value of ``G(j omega)`` by batched LU solves of ``(j omega I - A) X = B``.

    One step of iterative refinement with the residual and ``C X`` formed in extended precision
    (``numpy.longdouble``) makes the value accurate for the given matrices even when
    ``j omega I - A`` is badly conditioned (closed loops with poles at ``-1e10``).

    Parameters
    ----------
    mod : Model
        Prepared model (its original matrices are used).
    omega : ndarray
        Frequencies in rad/s (not on a pole).

    Returns
    -------
    ndarray
        ``sigma_max`` per frequency.
    """
    w = np.asarray(omega, dtype=float).reshape(-1)
    A, B, C = mod.raw
    n = A.shape[0]
    if n == 0:
        return _smax(np.broadcast_to(mod.D.astype(complex), (w.size, *mod.D.shape)))
    lhs = 1j * w[:, None, None] * np.eye(n) - A
    Bc = np.broadcast_to(B.astype(complex), (w.size, *B.shape))
    X = np.linalg.solve(lhs, Bc)
    # residual B - (j w I - A) X = B - j w X + A X, and C X, in extended precision
    Xe = X.astype(np.clongdouble)
    Ae = A.astype(np.longdouble)
    R = B.astype(np.longdouble) - 1j * w.astype(np.longdouble)[:, None, None] * Xe + Ae @ Xe
    Xr = Xe + np.linalg.solve(lhs, R.astype(complex)).astype(np.clongdouble)
    G = C.astype(np.longdouble) @ Xr + mod.D.astype(np.longdouble)
    return _smax(G.astype(complex))


def candidates(mod: Model) -> tuple[Array, Array]:
    """Candidate peak frequencies (rad/s) from the poles, with a relative search half-width each.

    Every pole ``lambda`` with damping ``zeta = |Re lambda| / |lambda|`` contributes the
    second-order resonance ``|lambda| sqrt(1 - 2 zeta^2)``, ``|Im lambda|`` and ``|lambda|``;
    ``0`` is always a candidate.  The half-width (in ``log omega``) is ``4 zeta``, clipped to
    ``[1e-9, 0.7]``: a few bandwidths of the mode.

    Parameters
    ----------
    mod : Model
        Prepared model.

    Returns
    -------
    tuple of ndarray
        Sorted unique frequencies in rad/s and their half-widths in ``log omega``.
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
    if sel.size == 0 or mod.residues is None:  # no cheap evaluator: the level sets do the work
        return w_best, s_best
    c, h, s_c = w0[sel].astype(float), h0[sel].astype(float), sig0[sel].astype(float)
    h_stop = np.maximum(_ZOOM_SHRINK * h, _ZOOM_FLOOR)
    mag = np.abs(mod.poles)
    # below this frequency sigma_max is its DC value (a candidate of its own): stop walking there
    w_floor = 1e-6 * float(np.min(mag[mag > 0])) if np.any(mag > 0) else 0.0
    t = np.linspace(-1.0, 1.0, _ZOOM_POINTS)
    mid = _ZOOM_POINTS // 2
    for _ in range(_ZOOM_ROUNDS):  # bounded zoom
        active = (h > h_stop) & (c > w_floor)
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
        # at an edge the maximum lies outside: move there and widen (geometric search)
        h[active] = np.where(edge, np.minimum(2.0 * ha, _ZOOM_MAX_WIDTH), ha * (2.0 / (_ZOOM_POINTS - 1)))
    for _ in range(2):  # parabola through (-h, 0, +h) in log omega
        W = c[:, None] * np.exp(h[:, None] * np.array([-1.0, 1.0])[None, :])
        S = sigma_modal(mod, W.reshape(-1)).reshape(W.shape)
        curv = S[:, 0] + S[:, 1] - 2.0 * s_c
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(curv < 0, 0.5 * h * (S[:, 0] - S[:, 1]) / curv, 0.0)
        step = np.clip(np.nan_to_num(step), -h, h)
        wv = c * np.exp(step)
        sv = sigma_modal(mod, wv)
        better = sv > s_c
        c, s_c = np.where(better, wv, c), np.where(better, sv, s_c)
        h = np.maximum(np.abs(step), _ZOOM_FLOOR)
    k = int(np.argmax(s_c))
    if s_c[k] > s_best:
        w_best, s_best = float(c[k]), float(s_c[k])
    return w_best, s_best
