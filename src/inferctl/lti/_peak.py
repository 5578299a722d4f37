"""Frequency-response peak search used by the H-infinity and L-infinity norms.

The steps of the level-set algorithm in :mod:`inferctl.lti.linf`: a balanced model with a modal
evaluator of ``sigma_max(G(j omega))`` (O(n m p) per frequency), candidate frequencies from the
poles, a vectorized local refinement of the best candidates (zooming grids), and the exact
evaluation used for every value that is reported: a solve with the complex Schur form of the
balanced ``A`` (O(n^2 m) per frequency, back substitution), refined against the given matrices
in extended precision until the correction is negligible, with batched LU solves where the
first correction is large (stiff systems).  See ``docs/norms.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["Model", "candidates", "prepare", "refine", "sigma_exact", "sigma_modal", "sigma_schur"]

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
    schur : tuple of ndarray
        ``(T, Z^H S^-1 B, C S Z, Z)`` of the complex Schur form ``S^-1 A S = Z T Z^H`` of the
        balanced ``A`` (``T`` upper triangular, ``Z`` unitary).
    scale : ndarray
        The balancing ``S = diag(scale)`` (powers of 2: exact).
    """

    A: Array
    B: Array
    C: Array
    D: Array
    raw: tuple[Array, Array, Array]
    poles: NDArray[np.complex128]
    residues: NDArray[np.complex128] | None
    schur: tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128],
                 NDArray[np.complex128]]
    scale: Array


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
        e = np.zeros((0, 0), dtype=complex)
        return Model(A, B, C, D, (A, B, C), np.zeros(0, dtype=complex),
                     np.zeros((0, D.size), dtype=complex), (e, B.astype(complex), C.astype(complex), e),
                     np.ones(0))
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
    # Schur form of the balanced A: the scaling s is by powers of 2 (exact), so
    # C (jw I - A)^-1 B = (C S)(jw I - S^-1 A S)^-1 (S^-1 B) exactly, and the Schur form's
    # backward error eps ||S^-1 A S|| is not that of the raw A (graded closed loops: 2e11 -> 5e5)
    T, Z = scipy.linalg.schur(Ab, output="complex", check_finite=False)
    Zh = np.conj(Z.T)
    return Model(Ab, Bb, Cb, D, (A, B, C), lam, residues,
                 (T, Zh @ (B / s[:, None]), (C * s[None, :]) @ Z, Z), s)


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
    """Largest singular value of ``G(j omega)`` from the modal residues (search evaluator).

    Parameters
    ----------
    mod : Model
        Prepared model.
    omega : ndarray
        Frequencies in rad/s.

    Returns
    -------
    ndarray
        ``sigma_max`` per frequency; without trusted residues, from the Schur form of the
        balanced ``A`` without refinement (:func:`sigma_schur`).
    """
    if mod.residues is None:
        return sigma_schur(mod, omega)
    p, m = mod.D.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        r = 1.0 / (1j * omega.reshape(-1)[:, None] - mod.poles[None, :])
    G = (r @ mod.residues).reshape(-1, p, m) + mod.D
    return _smax(G)


def _triangular_solve(T: NDArray[np.complex128], W: NDArray[np.complex128],
                      jw: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Solve ``(jw_k I - T) X_k = W_k`` for every ``k``, ``T`` upper triangular.

    Back substitution, row by row from the bottom, vectorized over the frequencies and columns:
    ``X_i = (W_i + sum_{l > i} T_il X_l) / (jw_k - T_ii)``.  Backward stable (Higham 2002,
    Thm 8.5); ``O(n^2 K m)`` work.

    Parameters
    ----------
    T : ndarray, shape (n, n)
        Upper triangular.
    W : ndarray, shape (n, K, m)
        Right-hand sides, one ``n x m`` block per frequency.
    jw : ndarray, shape (K,)
        ``j omega_k`` (rad/s).

    Returns
    -------
    ndarray, shape (n, K, m)
    """
    n, k, m = W.shape
    X = np.empty((n, k, m), dtype=complex)
    Xf = X.reshape(n, k * m)
    Wf = W.reshape(n, k * m)
    den = jw[:, None] - np.diag(T)[None, :]  # (K, n)
    for i in range(n - 1, -1, -1):
        acc = Wf[i] + T[i, i + 1:] @ Xf[i + 1:] if i < n - 1 else Wf[i].copy()
        Xf[i] = (acc.reshape(k, m) / den[:, i, None]).reshape(-1)
    return X


def _solve_shifted(mod: Model, R: NDArray[np.complex128], w: Array) -> NDArray[np.complex128]:
    """``(j omega I - A)^{-1} R`` per frequency via the Schur form; ``R`` of shape (n, K, m)."""
    T, _, _, Z = mod.schur
    n, k, m = R.shape
    Rt = (np.conj(Z.T) @ R.reshape(n, -1)).reshape(n, k, m)
    Xt = _triangular_solve(T, Rt, (1j * w).astype(complex))
    return (Z @ Xt.reshape(n, -1)).reshape(n, k, m)


def sigma_schur(mod: Model, omega: Array) -> Array:
    """Largest singular value of ``G(j omega)`` from the Schur form, unrefined (search only).

    ``G = (C S Z) (j omega I - T)^{-1} (Z^H S^-1 B) + D`` by back substitution: ``O(n^2 m)`` per
    frequency.  Backward stable for the balanced ``A``, but not accurate where the system is
    stiff against that backward error (wrong by 2.7x on an SB10AD closed loop with poles from
    0.7 to 3.5e10 rad/s, by 20x at DC next to a nearly cancelled pole at 2.7e-7 rad/s): it only
    places the points of the local search (:func:`refine`); every value that is reported, and
    the lower bound the level sets start from, is :func:`sigma_exact`.

    Parameters
    ----------
    mod : Model
        Prepared model.
    omega : ndarray
        Frequencies in rad/s (not on a pole).

    Returns
    -------
    ndarray
        ``sigma_max`` per frequency (search values).
    """
    w = np.asarray(omega, dtype=float).reshape(-1)
    T, ZhB, CZ, _ = mod.schur
    n = T.shape[0]
    if n == 0:
        return _smax(np.broadcast_to(mod.D.astype(complex), (w.size, *mod.D.shape)))
    m = ZhB.shape[1]
    Xt = _triangular_solve(T, np.broadcast_to(ZhB[:, None, :], (n, w.size, m)),
                           (1j * w).astype(complex))
    G = (CZ @ Xt.reshape(n, -1)).reshape(CZ.shape[0], w.size, m)
    with np.errstate(invalid="ignore", over="ignore"):
        sig = _smax(np.transpose(G, (1, 0, 2)) + mod.D)
    return np.nan_to_num(sig, nan=0.0, posinf=0.0)


#: largest relative size of the first refinement correction for which the Schur route is
#: trusted; above it, the dense LU route is used (both are then refined to convergence)
_REFINE_RTOL = 1e-6
#: a frequency is refined again while its last correction is above this fraction of ``X``: the
#: error left after a step is about the correction times the contraction factor (the first
#: correction's size), so below 1e-8 the next step changes ``G`` by less than about 1e-14
_REFINE_AGAIN = 1e-8
#: bound on the refinement steps per evaluation
_REFINE_STEPS = 4

Solve = Callable[[NDArray[np.complex128], NDArray[np.intp]], NDArray[np.complex128]]


def _refine_long_double(A: Array, B: Array, C: Array, D: Array, w: Array, X: NDArray[np.complex128],
                        solve: Solve) -> tuple[NDArray[np.complex128], Array]:
    """Refine ``X = (jw I - A)^{-1} B`` iteratively in long double; return ``C X + D``.

    Each step forms the residual ``B - j w X + A X`` in ``numpy.longdouble`` (``A`` real: two
    real products) and adds the correction ``solve(residual, idx)`` (the frequencies ``w[idx]``)
    to ``X`` held in long double.  Frequencies whose correction is above :data:`_REFINE_AGAIN`
    are refined again, at most :data:`_REFINE_STEPS` steps in all, so the value converges to
    the same digits whichever solver (or BLAS kernel and thread count) gave the first ``X``.
    ``X`` has shape ``(n, K, m)``.

    Returns
    -------
    tuple
        ``G`` of shape ``(K, p, m)`` and the relative size of the *first* correction per
        frequency (how far the solver's own ``X`` was off).
    """
    n, k, m = X.shape
    L = np.longdouble
    Ae, Ce = A.astype(L), C.astype(L)
    Xr, Xi = X.real.astype(L), X.imag.astype(L)
    first = np.full(k, np.inf)
    idx = np.arange(k)
    for step in range(_REFINE_STEPS):
        xr, xi = Xr[:, idx, :], Xi[:, idx, :]
        we = w[idx].astype(L)[None, :, None]
        Rr = B.astype(L)[:, None, :] + we * xi + (Ae @ xr.reshape(n, -1)).reshape(xr.shape)
        Ri = -we * xr + (Ae @ xi.reshape(n, -1)).reshape(xi.shape)
        dX = solve(Rr.astype(float) + 1j * Ri.astype(float), idx)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.sqrt(np.sum(np.abs(dX) ** 2, axis=(0, 2))
                          / np.sum(np.abs(xr.astype(float) + 1j * xi.astype(float)) ** 2, axis=(0, 2)))
        rel = np.nan_to_num(rel, nan=np.inf)
        Xr[:, idx, :] = xr + dX.real.astype(L)
        Xi[:, idx, :] = xi + dX.imag.astype(L)
        if step == 0:
            first = rel.copy()
        idx = idx[(rel > _REFINE_AGAIN) & np.isfinite(rel)]
        if idx.size == 0:
            break
    Gr = (Ce @ Xr.reshape(n, -1)).reshape(-1, k, m) + D.astype(L)[:, None, :]
    Gi = (Ce @ Xi.reshape(n, -1)).reshape(-1, k, m)
    G = Gr.astype(float) + 1j * Gi.astype(float)
    return np.transpose(G, (1, 0, 2)), first


def _sigma_lu(A: Array, B: Array, C: Array, D: Array, w: Array) -> Array:
    """Evaluate by the dense route: batched LU solves of ``(jw I - A) X = B``, refined in long double."""
    n, m = B.shape
    lhs = 1j * w[:, None, None] * np.eye(n) - A

    def solve(R: NDArray[np.complex128], idx: NDArray[np.intp]) -> NDArray[np.complex128]:
        return np.transpose(np.linalg.solve(lhs[idx], np.transpose(R, (1, 0, 2))), (1, 0, 2))

    X = solve(np.broadcast_to(B.astype(complex)[:, None, :], (n, w.size, m)), np.arange(w.size))
    G, _ = _refine_long_double(A, B, C, D, w, X, solve)
    return _smax(G)


def sigma_exact(mod: Model, omega: Array) -> Array:
    """Largest singular value of ``G(j omega)``, refined against the given matrices.

    ``X = (j omega I - A)^{-1} B`` from the Schur form of the balanced ``A`` (backward stable:
    the computed Schur form is that of ``A + E``, ``||E|| = O(eps ||S^-1 A S||)``), then one
    iterative refinement with the residual ``B - (j omega I - A) X`` and ``C X`` formed in
    extended precision (``numpy.longdouble``) with the given matrices, repeated where the
    correction is not yet negligible (:func:`_refine_long_double`).  Where the first correction
    is larger than :data:`_REFINE_RTOL` of ``X`` (stiff systems, ``||S^-1 A S|| eps`` not small
    against the slow poles: the Schur route's error is then not removed by one step), those
    frequencies are evaluated by batched LU solves of ``j omega I - A`` with partial pivoting
    (accurate on graded matrices), refined the same way.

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
    # the balanced coordinates: S^-1 A S, S^-1 B, C S are exact (powers of 2)
    s = mod.scale
    Ab, Bb, Cb = A * (s[None, :] / s[:, None]), B / s[:, None], C * s[None, :]
    k, m = w.size, B.shape[1]

    def solve(R: NDArray[np.complex128], idx: NDArray[np.intp]) -> NDArray[np.complex128]:
        return _solve_shifted(mod, R, w[idx])

    X = solve(np.broadcast_to(Bb.astype(complex)[:, None, :], (n, k, m)), np.arange(k))
    G, rel = _refine_long_double(Ab, Bb, Cb, mod.D, w, X, solve)
    sig = _smax(G)
    bad = ~(rel <= _REFINE_RTOL) | ~np.isfinite(sig)
    if np.any(bad):
        sig[bad] = _sigma_lu(A, B, C, mod.D, w[bad])
    return sig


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
    if sel.size == 0:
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
