"""D-scalings that commute with a block structure, and the Osborne balancing start.

For a structure (:mod:`inferctl.robust.blocks`) the scalings are ``D = diag(D_j)`` with
``D_j = d_j I`` for a full block and ``D_j`` Hermitian positive definite (``r x r``) for a
repeated scalar block ``delta I_r``; ``D_L`` acts on the rows of ``M`` and ``D_R`` on its
columns, so that ``mu(M) <= sigma_max(D_L M D_R^{-1})`` (Doyle 1982; Packard & Doyle 1993).
The optimization works with ``X = D^H D``, linear in a real parameter vector ``p``: one
parameter per full block and ``r^2`` per repeated block (the real and imaginary parts of a
Hermitian matrix).  See ``docs/robust.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure

__all__ = ["ScalingBasis", "d_from_params", "osborne_start", "scaling_basis", "scaling_matrices"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class ScalingBasis:
    """Basis of the scalings ``X = sum_i p_i E_i`` of a structure.

    Attributes
    ----------
    E_L : ndarray, shape (q, n_z, n_z)
        Basis in the row space of ``M`` (``X_L``).
    E_R : ndarray, shape (q, n_w, n_w)
        Basis in the column space of ``M`` (``X_R``).
    E_par : ndarray, shape (q, S, S)
        Basis of the compact block-diagonal ``X = diag(X_j)``, ``S = sum_j scale_size_j``.
    block_of : ndarray of int, shape (q,)
        Block index of each parameter.
    fixed_param : ndarray of bool, shape (q,)
        True where the parameter's block is fixed (skewed ``mu``).
    i0 : int
        The parameter held at 1 (normalization: ``D`` is defined up to a scalar).
    """

    E_L: CArray
    E_R: CArray
    E_par: CArray
    block_of: NDArray[np.intp]
    fixed_param: NDArray[np.bool_]
    i0: int

    @property
    def q(self) -> int:
        """Number of parameters (including the normalized one)."""
        return int(self.E_L.shape[0])

    @property
    def free(self) -> NDArray[np.intp]:
        """Indices of the optimized parameters (all but ``i0``)."""
        return np.array([i for i in range(self.q) if i != self.i0], dtype=np.intp)


def scaling_basis(structure: BlockStructure) -> ScalingBasis:
    """Build the scaling basis of ``structure``.

    Parameters
    ----------
    structure : BlockStructure
        The block structure.

    Returns
    -------
    ScalingBasis
    """
    nz, nw = structure.n_z, structure.n_w
    S = sum(b.scale_size for b in structure.blocks)
    EL, ER, EP, blk, fx = [], [], [], [], []
    rs, cs = structure.row_slices(), structure.col_slices()
    k = 0
    for j, b in enumerate(structure.blocks):
        s = b.scale_size
        mats: list[CArray] = []
        if b.kind == "full":
            mats.append(np.ones((1, 1), complex))
        else:
            for a in range(s):
                e = np.zeros((s, s), complex)
                e[a, a] = 1.0
                mats.append(e)
            for a in range(s):
                for c in range(a + 1, s):
                    e = np.zeros((s, s), complex)
                    e[a, c] = e[c, a] = 1.0
                    mats.append(e)
                    e = np.zeros((s, s), complex)
                    e[a, c], e[c, a] = 1j, -1j
                    mats.append(e)
        for e in mats:
            eL = np.zeros((nz, nz), complex)
            eR = np.zeros((nw, nw), complex)
            eP = np.zeros((S, S), complex)
            big = e if b.kind == "repeated" else e[0, 0] * np.eye(b.n_z)
            eL[rs[j], rs[j]] = big
            eR[cs[j], cs[j]] = big if b.kind == "repeated" else e[0, 0] * np.eye(b.n_w)
            eP[k : k + s, k : k + s] = e
            EL.append(eL)
            ER.append(eR)
            EP.append(eP)
            blk.append(j)
            fx.append(b.fixed)
        k += s
    blk_a = np.array(blk, dtype=np.intp)
    fx_a = np.array(fx, dtype=bool)
    # normalize on the first parameter of a free full block if any, else the first parameter
    full_free = [i for i, j in enumerate(blk) if structure.blocks[j].kind == "full" and not fx[i]]
    full_any = [i for i, j in enumerate(blk) if structure.blocks[j].kind == "full"]
    i0 = full_free[0] if full_free else (full_any[0] if full_any else 0)
    return ScalingBasis(np.array(EL), np.array(ER), np.array(EP), blk_a, fx_a, i0)


def osborne_start(M: CArray, structure: BlockStructure, basis: ScalingBasis, *,
                  sweeps: int = 30) -> Array:
    """Osborne balancing of the block norms of ``M``: a start for the scaling optimization.

    Balances the Frobenius norms of the off-diagonal blocks of ``D M D^{-1}`` with one scalar
    ``d_j`` per block (Osborne 1960, applied blockwise as in Packard & Doyle 1993, Sec. 9.1).

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Their structure.
    basis : ScalingBasis
        From :func:`scaling_basis`.
    sweeps : int
        Number of balancing sweeps (bounded).

    Returns
    -------
    ndarray, shape (n_freq, q)
        Parameters ``p`` of ``X = D^H D`` with ``p[i0] = 1``.
    """
    nf = M.shape[0]
    rs, cs = structure.row_slices(), structure.col_slices()
    k = structure.n_blocks
    N2 = np.empty((nf, k, k))
    for i in range(k):
        for j in range(k):
            N2[:, i, j] = np.sum(np.abs(M[:, rs[i], cs[j]]) ** 2, axis=(1, 2))
    offd = ~np.eye(k, dtype=bool)
    N2 = N2 * offd
    tiny = 1e-300 + 1e-30 * np.max(N2, axis=(1, 2), keepdims=True)[:, :, 0]
    logd = np.zeros((nf, k))
    for _ in range(sweeps):
        for i in range(k):
            r = np.exp(2 * (logd[:, i : i + 1] - logd)) * N2[:, i, :]  # row i of D M D^-1 (squared)
            c = np.exp(2 * (logd - logd[:, i : i + 1])) * N2[:, :, i]  # column i
            rn, cn = r.sum(axis=1) + tiny[:, 0], c.sum(axis=1) + tiny[:, 0]
            logd[:, i] += 0.25 * (np.log(cn) - np.log(rn))
        logd = np.clip(logd - logd[:, :1], -7.0, 7.0)  # d^2 within 1e+-6, inside the box
    d2 = np.exp(2 * logd)  # X_j = d_j^2 I
    p = np.zeros((nf, basis.q))
    for i in range(basis.q):
        e = basis.E_par[i]
        if np.allclose(e.imag, 0) and np.count_nonzero(e) == 1:  # a diagonal entry
            p[:, i] = d2[:, basis.block_of[i]]
    return p / p[:, basis.i0 : basis.i0 + 1]


def _herm_sqrt(X: CArray) -> CArray:
    lam, V = np.linalg.eigh(X)
    return np.asarray((V * np.sqrt(np.clip(lam, 0, None))[..., None, :]) @ np.conj(np.swapaxes(V, -1, -2)))


def d_from_params(p: Array, structure: BlockStructure, basis: ScalingBasis) -> tuple[CArray, ...]:
    """Per-block scalings ``D_j = X_j^{1/2}`` from parameters ``p`` (``(n_freq, q)``).

    Parameters
    ----------
    p : ndarray, shape (n_freq, q)
        Scaling parameters.
    structure : BlockStructure
        Structure.
    basis : ScalingBasis
        Its basis.

    Returns
    -------
    tuple of ndarray
        One array ``(n_freq, s_j, s_j)`` per block (``s_j = 1`` for full blocks).
    """
    Xp = np.einsum("fi,iab->fab", p, basis.E_par)
    out = []
    k = 0
    for b in structure.blocks:
        s = b.scale_size
        out.append(_herm_sqrt(Xp[:, k : k + s, k : k + s]))
        k += s
    return tuple(out)


def scaling_matrices(structure: BlockStructure, d_blocks: tuple[CArray, ...]) -> tuple[CArray, CArray]:
    """Assemble ``D_L`` (``(n_freq, n_z, n_z)``) and ``D_R`` (``(n_freq, n_w, n_w)``) from blocks.

    Parameters
    ----------
    structure : BlockStructure
        Structure.
    d_blocks : tuple of ndarray
        Per-block scalings as returned by :func:`d_from_params`.

    Returns
    -------
    (ndarray, ndarray)
        ``D_L`` and ``D_R``.
    """
    nf = d_blocks[0].shape[0]
    DL = np.zeros((nf, structure.n_z, structure.n_z), complex)
    DR = np.zeros((nf, structure.n_w, structure.n_w), complex)
    for b, rs, cs, D in zip(structure.blocks, structure.row_slices(), structure.col_slices(),
                            d_blocks, strict=True):
        if b.kind == "full":
            DL[:, rs, rs] = D[:, 0, 0][:, None, None] * np.eye(b.n_z)
            DR[:, cs, cs] = D[:, 0, 0][:, None, None] * np.eye(b.n_w)
        else:
            DL[:, rs, rs] = D
            DR[:, cs, cs] = D
    return DL, DR
