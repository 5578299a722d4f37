"""Block-diagonal (modal) realizations with a bounded transformation.

The state space is first balanced by an exact power-of-two diagonal scaling
(:func:`~inferctl.lti.realization.balance_states`): a controller from a synthesis often has
eigenvector conditions of 1e6 in its own coordinates and of 10 after balancing.  The state
matrix is then brought to real Schur form by an orthogonal transformation, and the Schur
form is then block-diagonalized by solving one Sylvester equation per split (Bavely & Stewart,
"An algorithm for computing reducing subspaces by block diagonalization", SIAM J. Numer.
Anal. 16, 1979; Golub & Van Loan, *Matrix Computations*, Sec. 7.6.3).  Splitting the leading
cluster ``T11`` off the rest ``T22`` of ``[[T11, T12], [0, T22]]`` takes the transformation
``S = [[I, X], [0, I]]`` with ``T11 X - X T22 = -T12``; its 2-norm condition number is
``((sqrt(s^2 + 4) + s) / 2)^2`` with ``s = ||X||_2``.  When that exceeds ``cond_max`` (the
eigenvalues of the two parts are too close, ``||X||`` grows like ``1/sep(T11, T22)``), the
eigenvalue of the rest nearest to the cluster is moved next to it (LAPACK ``trsen``, an
orthogonal reordering) and the split is tried again: close eigenvalues end up in one block
instead of blowing up the transformation (the rule of MATLAB's ``bdschur``; this is our own
implementation).  Every loop is bounded by the number of eigenvalues.

Each isolated complex pair ``sigma +- j omega`` is then put in the normal ("coupled", Gold &
Rader 1967) form ``[[sigma, omega], [-omega, sigma]]`` by the real basis ``[Re v, Im v]`` of
its eigenvector, with the phase of ``v`` chosen to make the two columns orthogonal (the best
conditioned such basis).  A final power-of-two scaling per block (exact in floating point)
balances the block's rows of ``B`` against its columns of ``C``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from inferctl.errors import DataError, ShapeError
from inferctl.lti.realization import balance_states

__all__ = ["ModalBlock", "ModalRealization", "block_diagonal_schur", "modal_realization"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ModalBlock:
    """One diagonal block of a block-diagonal realization.

    Attributes
    ----------
    start : int
        Index of its first state.
    size : int
        Number of its states.
    kind : str
        ``"real"`` (1x1), ``"complex"`` (2x2 normal form ``[[sigma, omega], [-omega,
        sigma]]``, ``omega > 0``) or ``"cluster"`` (close eigenvalues kept together, a
        quasi-upper-triangular Schur block).
    eigenvalues : ndarray of complex
        Its eigenvalues.
    """

    start: int
    size: int
    kind: str
    eigenvalues: NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class ModalRealization:
    """A state space in block-diagonal form, ``x = T x_modal``.

    Attributes
    ----------
    A, B, C, D : ndarray
        The block-diagonal realization ``(T^-1 A T, T^-1 B, C T, D)`` (off-diagonal blocks
        of ``A`` exactly zero).
    T, T_inv : ndarray
        The transformation and its inverse.
    cond : float
        2-norm condition number of the non-diagonal part of ``T`` (the Schur, Sylvester and
        normal-form steps); the power-of-two diagonal scalings before and after are exact
        and left out.
    blocks : tuple of ModalBlock
        The diagonal blocks, ordered by the angle of their eigenvalues, then modulus.
    """

    A: Array
    B: Array
    C: Array
    D: Array
    T: Array
    T_inv: Array
    cond: float
    blocks: tuple[ModalBlock, ...]


def _eigen_blocks(T: Array) -> list[tuple[int, int]]:
    """``(start, size)`` of the 1x1 and 2x2 diagonal blocks of a quasi-triangular matrix."""
    out, i, n = [], 0, T.shape[0]
    while i < n:
        size = 2 if i + 1 < n and T[i + 1, i] != 0.0 else 1
        out.append((i, size))
        i += size
    return out


def _split_cond(X: Array) -> float:
    s = float(np.linalg.norm(X, 2)) if X.size else 0.0
    return ((np.sqrt(s * s + 4.0) + s) / 2.0) ** 2


def _nearest_block(S: Array, p: int) -> tuple[int, int]:
    """Return the diagonal block of ``S[p:, p:]`` with eigenvalues nearest to those of ``S[:p, :p]``."""
    lam_c = np.linalg.eigvals(S[:p, :p])
    best, best_d = (p, 1), np.inf
    for start, size in _eigen_blocks(S[p:, p:]):
        lam = np.linalg.eigvals(S[p + start:p + start + size, p + start:p + start + size])
        d = float(np.min(np.abs(lam_c[:, None] - lam[None, :])))
        if d < best_d:
            best, best_d = (p + start, size), d
    return best


def _reorder(S: Array, select: NDArray[np.int32]) -> tuple[Array, Array, int] | None:
    """Orthogonal reordering bringing the selected eigenvalues to the top (LAPACK ``dtrsen``).

    Returns the reordered matrix, the orthogonal factor and the number of selected states.
    """
    ts, qs, _, _, n_sel, _, _, info = scipy.linalg.lapack.dtrsen(select, S, np.eye(S.shape[0]),
                                                                 job="N")
    return None if info != 0 else (np.asarray(ts), np.asarray(qs), int(n_sel))


def _split_leading(S: Array, cond_max: float) -> tuple[Array, Array, int, Array]:
    """Grow the leading cluster of ``S`` until it splits off with ``cond(S_split) <= cond_max``.

    Returns the reordered ``S``, the orthogonal reordering ``Q``, the cluster size ``p`` and
    the Sylvester solution ``X`` (empty when the cluster is all of ``S``).
    """
    m = S.shape[0]
    Q = np.eye(m)
    p = _eigen_blocks(S)[0][1]
    for _ in range(m):  # each pass adds at least one eigenvalue to the cluster
        if p >= m:
            return S, Q, m, np.zeros((m, 0))
        x, scale, info = scipy.linalg.lapack.dtrsyl(S[:p, :p], S[p:, p:], -S[:p, p:], isgn=-1)
        X = np.asarray(x) / scale if info == 0 and scale > 0 else np.full((p, m - p), np.inf)
        if np.all(np.isfinite(X)) and _split_cond(X) <= cond_max:
            return S, Q, p, X
        start, size = _nearest_block(S, p)
        select = np.zeros(m, dtype=np.int32)
        select[:p] = 1
        select[start:start + size] = 1
        moved = _reorder(S, select)
        if moved is None:  # LAPACK cannot swap them (too close): keep the rest in this block
            return S, Q, m, np.zeros((m, 0))
        S, Qs, p_new = moved
        Q = Q @ Qs
        p = max(p_new, p + 1)  # dtrsen counts a selected pair whole
    return S, Q, m, np.zeros((m, 0))


def block_diagonal_schur(A: Array, *, cond_max: float = 1e8) -> tuple[Array, Array, list[tuple[int, int]]]:
    """Block-diagonalize ``A`` from its real Schur form with bounded Sylvester splits.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Real matrix.
    cond_max : float
        Largest allowed 2-norm condition number of each split's transformation ``[[I, X],
        [0, I]]`` (>= 1; the total condition number is at most the product over the splits).

    Returns
    -------
    T_blk : ndarray, shape (n, n)
        Block-diagonal, quasi-upper-triangular blocks (off-diagonal blocks exactly zero).
    V : ndarray, shape (n, n)
        The transformation, ``A V = V T_blk`` (up to rounding).
    blocks : list of (int, int)
        ``(start, size)`` of the diagonal blocks.

    Raises
    ------
    ShapeError
        If ``A`` is not square.
    DataError
        If ``A`` has NaN or inf entries or ``cond_max < 1``.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ShapeError(f"A must be square, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise DataError("A has NaN or inf entries; the block-diagonal form needs finite data")
    if not cond_max >= 1.0:
        raise DataError(f"cond_max must be >= 1, got {cond_max}")
    n = A.shape[0]
    T, V = scipy.linalg.schur(A, output="real")
    blocks: list[tuple[int, int]] = []
    k = 0
    while k < n:  # each pass fixes at least one more state
        S, Q, p, X = _split_leading(T[k:, k:].copy(), cond_max)
        T[k:, k:] = S
        V[:, k:] = V[:, k:] @ Q
        if X.size:
            V[:, k + p:] += V[:, k:k + p] @ X
            T[k:k + p, k + p:] = 0.0
        blocks.append((k, p))
        k += p
    return T, V, blocks


def _normal_pair(Ab: Array) -> tuple[Array, Array]:
    """Basis ``W`` with ``W^-1 Ab W = [[sigma, omega], [-omega, sigma]]``, ``omega > 0``."""
    lam, vecs = np.linalg.eig(Ab)
    j = int(np.argmax(lam.imag))
    v = vecs[:, j]
    a, b = v.real, v.imag
    theta = 0.5 * np.arctan2(2.0 * float(a @ b), float(a @ a - b @ b))
    v = v * np.exp(-1j * theta)  # Re v orthogonal to Im v
    W = np.column_stack([v.real, v.imag])
    sigma, omega = float(lam[j].real), float(lam[j].imag)
    return W, np.array([[sigma, omega], [-omega, sigma]])


def _order_key(lam: NDArray[np.complex128]) -> tuple[float, float]:
    return float(np.min(np.abs(np.angle(lam)))), float(np.max(np.abs(lam)))


def modal_realization(A: Array, B: Array, C: Array, D: Array, *,
                      cond_max: float = 1e8) -> ModalRealization:
    """Block-diagonal realization of ``(A, B, C, D)``: 1x1 real, 2x2 normal-form and cluster blocks.

    Parameters
    ----------
    A, B, C, D : ndarray
        The state space, shapes ``(n, n), (n, m), (p, n), (p, m)``.
    cond_max : float
        Bound on each split's condition number (:func:`block_diagonal_schur`).

    Returns
    -------
    ModalRealization
        The realization, its transformation and its blocks.

    Raises
    ------
    ShapeError
        If the matrices do not fit together.
    DataError
        For non-finite entries.
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    n = A.shape[0] if A.size else 0
    A = A.reshape(n, n)
    if n == 0:  # a static gain
        B, C = np.zeros((0, D.shape[1])), np.zeros((D.shape[0], 0))
    if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise ShapeError(f"A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape} do not fit together")
    if not all(np.all(np.isfinite(M)) for M in (B, C, D)):
        raise DataError("B, C or D has NaN or inf entries")
    t = balance_states(A, B, C) if n else np.ones(0)  # exact diagonal scaling first
    Tb, V, raw = block_diagonal_schur(A * t[None, :] / t[:, None], cond_max=cond_max)
    pieces: list[tuple[tuple[float, float], str, Array, Array, NDArray[np.complex128]]] = []
    for start, size in raw:
        sl = slice(start, start + size)
        Ab, Vb = Tb[sl, sl], V[:, sl]
        lam = np.asarray(np.linalg.eigvals(Ab), dtype=complex)
        kind = "real" if size == 1 else "cluster"
        if size == 2 and np.all(np.abs(lam.imag) > 0):
            W, Ab = _normal_pair(Ab)
            Vb, kind = Vb @ W, "complex"
        pieces.append((_order_key(lam), kind, Ab, Vb, lam))
    pieces.sort(key=lambda pc: pc[0])
    Am = np.zeros((n, n))
    Tm = np.zeros((n, n))
    blocks, k = [], 0
    for _, kind, Ab, Vb, lam in pieces:
        size = Ab.shape[0]
        Am[k:k + size, k:k + size] = Ab
        Tm[:, k:k + size] = Vb
        blocks.append(ModalBlock(k, size, kind, np.sort_complex(lam)))
        k += size
    cond = float(np.linalg.cond(Tm)) if n else 1.0
    Tm = t[:, None] * Tm
    T_inv = np.asarray(np.linalg.solve(Tm, np.eye(n)) if n else np.zeros((0, 0)), dtype=float)
    Bm, Cm = T_inv @ B, C @ Tm
    for blk in blocks:  # power-of-two balance of the block's B rows against its C columns
        sl = slice(blk.start, blk.start + blk.size)
        nb, nc = float(np.linalg.norm(Bm[sl])), float(np.linalg.norm(Cm[:, sl]))
        if nb > 0 and nc > 0:
            f = float(np.exp2(np.round(0.5 * np.log2(nb / nc))))
            Bm[sl] /= f
            Cm[:, sl] *= f
            Tm[:, sl] *= f
            T_inv[sl] /= f
    return ModalRealization(Am, Bm, Cm, D.copy(), Tm, T_inv, cond, tuple(blocks))
