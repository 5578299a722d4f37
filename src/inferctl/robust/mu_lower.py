"""Lower bound of the structured singular value by power iteration (Packard, Fan & Doyle 1988).

``mu_Delta(M) = max { rho(Q M) : Q in Delta, sigma_max(Q) <= 1 }`` (Packard & Doyle 1993,
Thm 6.?) so every unit ``Q`` of the structure certifies ``mu >= rho(Q M)``.  The power iteration
looks for the vectors of the local-maximum conditions

    M b = beta a,   M^H z = beta w,   b = Q a,   z = Q^H w,

with ``Q_j = w_j a_j^H / (|w_j| |a_j|)`` for a full block and ``Q_j = q_j I``,
``q_j = a_j^H w_j / |a_j^H w_j|`` for a repeated scalar (the alignment that maximizes
``Re(w^H Q a)``; derivation in docs/robust.md).  After every few sweeps ``Q`` is formed from the
current vectors and ``rho(Q M)`` is evaluated; the best value found is returned, so the result is
a valid lower bound whether or not the iteration converged.  All frequencies are iterated at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure, as_matrix_stack

__all__ = ["MuLowerBound", "mu_lower_bound", "unit_perturbation"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]
_EPS = 1e-300


@dataclass(frozen=True, eq=False)
class MuLowerBound:
    """Power-iteration lower bound per frequency.

    Attributes
    ----------
    value : ndarray, shape (n_freq,)
        ``rho(Q M)`` for the best unit perturbation direction ``Q`` found.
    perturbation : ndarray, shape (n_freq, n_w, n_z)
        That ``Q`` (block diagonal, ``sigma_max(Q_j) = 1``); ``Q / value`` makes
        ``I - M Q / value`` singular.
    structure : BlockStructure
        The structure used.
    """

    value: Array
    perturbation: CArray
    structure: BlockStructure = field(repr=False)

    @property
    def peak(self) -> float:
        """Largest value over the grid."""
        return float(np.max(self.value))


def _bnorm(x: CArray, sl: slice) -> Array:
    return np.asarray(np.linalg.norm(x[:, sl], axis=1))


def unit_perturbation(a: CArray, w: CArray, structure: BlockStructure) -> CArray:
    """Build the unit perturbation ``Q(a, w)`` of the structure aligned with ``a`` (rows) and ``w`` (columns).

    Parameters
    ----------
    a : ndarray, shape (n_freq, n_z)
        Vectors in the output space of ``M``.
    w : ndarray, shape (n_freq, n_w)
        Vectors in the input space of ``M``.
    structure : BlockStructure
        Structure.

    Returns
    -------
    ndarray, shape (n_freq, n_w, n_z)
        Block-diagonal ``Q`` with ``sigma_max(Q_j) = 1``.
    """
    nf = a.shape[0]
    Q = np.zeros((nf, structure.n_w, structure.n_z), complex)
    for b, rs, cs in zip(structure.blocks, structure.row_slices(), structure.col_slices(),
                         strict=True):
        aj, wj = a[:, rs], w[:, cs]
        if b.kind == "full":
            na = np.linalg.norm(aj, axis=1)
            nw = np.linalg.norm(wj, axis=1)
            ok = (na > _EPS) & (nw > _EPS)
            blk = wj[:, :, None] * np.conj(aj)[:, None, :] / np.where(ok, na * nw, 1.0)[:, None, None]
            fallback = np.zeros((b.n_w, b.n_z), complex)
            fallback[0, 0] = 1.0
            Q[:, cs, rs] = np.where(ok[:, None, None], blk, fallback)
        else:
            s = np.einsum("fi,fi->f", np.conj(aj), wj)
            q = np.where(np.abs(s) > _EPS, s / np.maximum(np.abs(s), _EPS), 1.0)
            Q[:, cs, rs] = q[:, None, None] * np.eye(b.n_z)
    return Q


def _rho(Q: CArray, M: CArray) -> Array:
    return np.asarray(np.max(np.abs(np.linalg.eigvals(Q @ M)), axis=1))


def _iterate(M: CArray, st: BlockStructure, b: CArray, w: CArray, n_iter: int,
             check_every: int) -> tuple[Array, CArray]:
    nf = M.shape[0]
    MH = np.conj(np.swapaxes(M, 1, 2))
    best = np.zeros(nf)
    bestQ = np.zeros((nf, st.n_w, st.n_z), complex)
    rs_all, cs_all = st.row_slices(), st.col_slices()
    for k in range(n_iter):
        a = np.einsum("fij,fj->fi", M, b)
        a /= np.maximum(np.linalg.norm(a, axis=1), _EPS)[:, None]
        z = np.zeros((nf, st.n_z), complex)
        for blk, rs, cs in zip(st.blocks, rs_all, cs_all, strict=True):
            if blk.kind == "full":
                z[:, rs] = a[:, rs] * (_bnorm(w, cs) / np.maximum(_bnorm(a, rs), _EPS))[:, None]
            else:
                s = np.einsum("fi,fi->f", np.conj(a[:, rs]), w[:, cs])
                q = np.where(np.abs(s) > _EPS, s / np.maximum(np.abs(s), _EPS), 1.0)
                z[:, rs] = np.conj(q)[:, None] * w[:, cs]
        w = np.einsum("fij,fj->fi", MH, z)
        w /= np.maximum(np.linalg.norm(w, axis=1), _EPS)[:, None]
        b = np.zeros((nf, st.n_w), complex)
        for blk, rs, cs in zip(st.blocks, rs_all, cs_all, strict=True):
            if blk.kind == "full":
                b[:, cs] = w[:, cs] * (_bnorm(a, rs) / np.maximum(_bnorm(w, cs), _EPS))[:, None]
            else:
                s = np.einsum("fi,fi->f", np.conj(a[:, rs]), w[:, cs])
                q = np.where(np.abs(s) > _EPS, s / np.maximum(np.abs(s), _EPS), 1.0)
                b[:, cs] = q[:, None] * a[:, rs]
        if (k + 1) % check_every == 0 or k == n_iter - 1:
            Q = unit_perturbation(a, w, st)
            r = _rho(Q, M)
            up = r > best
            best[up] = r[up]
            bestQ[up] = Q[up]
    return best, bestQ


def mu_lower_bound(
    M: object,
    structure: BlockStructure,
    *,
    start: tuple[CArray, CArray] | None = None,
    n_iter: int = 60,
    n_random: int = 2,
    seed: int = 0,
) -> MuLowerBound:
    """Lower bound of ``mu_Delta(M)`` per frequency by power iteration (eq. (3.8)).

    Parameters
    ----------
    M : array_like, shape (n_z, n_w) or (n_freq, n_z, n_w), or FrequencyResponse
        Matrices, frequency first.
    structure : BlockStructure
        Structure (fixed marks ignored).
    start : (ndarray, ndarray), optional
        Start vectors ``(b, w)``, both ``(n_freq, n_w)``, e.g. from the singular vectors of the
        optimally scaled matrix (:func:`inferctl.robust.mu.mu_bounds` does this).
    n_iter : int
        Sweeps per start (bounded).
    n_random : int
        Additional random starts (seeded, reproducible).
    seed : int
        Seed of the random starts.

    Returns
    -------
    MuLowerBound
    """
    st = structure.sub(range(structure.n_blocks), unfix=True)
    A = as_matrix_stack(M, st)
    nf = A.shape[0]
    starts: list[tuple[CArray, CArray]] = []
    if start is not None:
        starts.append((np.asarray(start[0], complex), np.asarray(start[1], complex)))
    _, _, Vh = np.linalg.svd(A)
    v = np.conj(Vh[:, 0, :])
    starts.append((v, v))
    rng = np.random.default_rng(seed)
    for _ in range(n_random):
        r = rng.standard_normal((nf, st.n_w)) + 1j * rng.standard_normal((nf, st.n_w))
        starts.append((r, r))
    best = np.zeros(nf)
    bestQ = np.zeros((nf, st.n_w, st.n_z), complex)
    for b0, w0 in starts:
        val, Q = _iterate(A, st, b0, w0, n_iter, check_every=5)
        up = val > best
        best[up] = val[up]
        bestQ[up] = Q[up]
    return MuLowerBound(best, bestQ, st)
