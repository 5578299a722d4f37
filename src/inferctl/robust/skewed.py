"""Skewed structured singular value (thesis Def. 7.1, eq. (7.1), (7.2), (7.5)).

The uncertainty blocks are *fixed* at their validated bound ``sigma(Delta) < 1``; skewed ``mu``
is the inverse of the smallest performance block ``Delta_P`` that, together with some admissible
``Delta``, makes ``I - M diag(Delta_P, Delta)`` singular (eq. (7.1)).  Scaling the performance
block shows ``mu_s(M) = alpha`` exactly where ``mu(M diag(I_P / alpha, I_Delta)) = 1``,
equivalently ``mu(M U) = alpha`` with ``U = diag(I_P, alpha I_Delta)``.  Note: the printed
eq. (7.5) puts ``1/mu_s`` on the uncertainty channels; with ``Delta`` fixed at unit size it must be
``mu_s`` (check with a diagonal ``M``: ``mu_s = |m_P|``), see docs/robust.md.

Upper bound: the D-scaled bound of the scaled matrix, solved directly as the skewed generalized
eigenvalue problem ``M^H X_L M <= diag(t X_R,P, X_R,Delta)``, ``mu_s_ub = sqrt(t_min)``
(:mod:`inferctl.robust.centers`), which is the bisection of eq. (7.5) done in one solve.
Lower bound: for any admissible ``Q_Delta`` the closed upper loop ``F_u(M, Q_Delta)`` has
performance ``mu_{Delta_P}(F_u(M, Q_Delta)) <= mu_s(M)``; ``Q_Delta`` comes from the power
iteration on the critically scaled matrix.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ShapeError
from inferctl.robust.blocks import BlockStructure, as_matrix_stack
from inferctl.robust.centers import CentersOptions, level_of, solve_centers
from inferctl.robust.mu import scaled_singular_start
from inferctl.robust.mu_lower import mu_lower_bound
from inferctl.robust.mu_upper import MuUpperBound, mu_upper_bound
from inferctl.robust.scalings import d_from_params, osborne_start, scaling_basis

__all__ = ["SkewedMu", "close_fixed_blocks", "skew_columns", "skewed_mu"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class SkewedMu:
    """Skewed ``mu`` bounds per frequency.

    Attributes
    ----------
    upper : ndarray, shape (n_freq,)
        Upper bound (``inf`` where robust stability is not certified).
    lower : ndarray, shape (n_freq,)
        Lower bound (``inf`` where an admissible ``Delta`` destabilizes).
    rs_upper : ndarray, shape (n_freq,)
        Upper bound of ``mu`` of the fixed blocks alone (robust stability needs ``< 1``).
    d_blocks : tuple of ndarray
        Scalings attaining ``upper`` (per block ``(n_freq, s_j, s_j)``).
    structure : BlockStructure
        The structure (with its fixed marks).
    """

    upper: Array
    lower: Array
    rs_upper: Array
    d_blocks: tuple[CArray, ...]
    structure: BlockStructure = field(repr=False)

    @property
    def peak(self) -> float:
        """Largest upper bound over the grid."""
        return float(np.max(self.upper))

    @property
    def robustly_stable(self) -> bool:
        """True if the fixed blocks' ``mu`` upper bound is below 1 at every frequency."""
        return bool(np.all(self.rs_upper < 1.0))


def skew_columns(M: CArray, structure: BlockStructure, alpha: Array | float) -> CArray:
    """``M diag(I_P, alpha I_Delta)``: the fixed blocks' columns times ``alpha`` (eq. (7.5), (7.6)).

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Structure with fixed blocks.
    alpha : float or ndarray, shape (n_freq,)
        Scale.

    Returns
    -------
    ndarray
        The scaled matrices.
    """
    out = np.array(M, dtype=complex, copy=True)
    fc = structure.col_index(structure.indices(True))
    a = np.broadcast_to(np.asarray(alpha, dtype=float), (M.shape[0],))
    out[:, :, fc] *= a[:, None, None]
    return out


def close_fixed_blocks(M: CArray, structure: BlockStructure, Q: CArray) -> tuple[CArray, Array]:
    """Close the fixed blocks with ``Q``: ``F_u(M, Q) = M_PP + M_PD Q (I - M_DD Q)^{-1} M_DP``.

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Structure with fixed blocks.
    Q : ndarray, shape (n_freq, n_w_fixed, n_z_fixed)
        Perturbation of the fixed blocks.

    Returns
    -------
    (ndarray, ndarray)
        ``F_u`` (``(n_freq, n_z_P, n_w_P)``) and ``sigma_min(I - M_DD Q)`` (0: singular).
    """
    fi, pi = structure.indices(True), structure.indices(False)
    fr, fc = structure.row_index(fi), structure.col_index(fi)
    pr, pc = structure.row_index(pi), structure.col_index(pi)
    Mpp = M[:, pr][:, :, pc]
    Mpf = M[:, pr][:, :, fc]
    Mfp = M[:, fr][:, :, pc]
    Mff = M[:, fr][:, :, fc]
    IA = np.eye(fr.size) - Mff @ Q
    smin = np.linalg.svd(IA, compute_uv=False)[:, -1]
    ok = smin > 1e-13
    IA = np.where(ok[:, None, None], IA, np.eye(fr.size))
    F = Mpp + Mpf @ Q @ np.linalg.solve(IA, Mfp)
    return F, np.asarray(smin)


def _start(M: CArray, st: BlockStructure, rs: MuUpperBound) -> tuple[Array, NDArray[np.bool_]]:
    """Feasible start: fixed-block scalings from their own bound, free ones shrunk until feasible."""
    basis = scaling_basis(st)
    p = osborne_start(M, st, basis)
    fixed = st.indices(True)
    # copy the fixed blocks' scalings of the sub-problem (same parameter order within blocks)
    # where the fixed blocks' mu is negligible (e.g. 0 for the dual-Youla set with K_exp) any
    # scaling certifies it: take 1 rather than the arbitrary (possibly extreme) optimizer output
    sub_params = np.where((rs.value <= 1e-8)[:, None], 1.0, rs.params)
    k_sub = 0
    for j in fixed:
        idx = np.nonzero(basis.block_of == j)[0]
        p[:, idx] = sub_params[:, k_sub : k_sub + idx.size]
        k_sub += idx.size
    free_par = ~basis.fixed_param
    eps = np.ones(M.shape[0])
    ok = np.zeros(M.shape[0], dtype=bool)
    p_try = p.copy()
    for _ in range(80):
        p_try = p.copy()
        p_try[:, free_par] *= eps[:, None]
        t = level_of(M, p_try, st, basis)
        ok = np.isfinite(t)
        if ok.all():
            break
        eps = np.where(ok, eps, eps * 0.25)
    p_try = p_try / p_try[:, basis.i0 : basis.i0 + 1]
    return p_try, ok


def skewed_mu(
    M: object,
    structure: BlockStructure,
    options: CentersOptions | None = None,
    *,
    n_iter: int = 60,
) -> SkewedMu:
    """Skewed ``mu`` per frequency: upper bound (eq. (7.5)) and lower bound (Def. 7.1).

    Parameters
    ----------
    M : array_like, shape (n_freq, n_z, n_w) or FrequencyResponse
        Matrices (closed loop with uncertainty and performance channels).
    structure : BlockStructure
        Structure; blocks with ``fixed=True`` are the unit-bounded uncertainty (eq. (7.2)), the
        others the performance blocks.
    options : CentersOptions, optional
        Options of the scaling optimization.
    n_iter : int
        Power-iteration sweeps of the lower bound.

    Returns
    -------
    SkewedMu

    Raises
    ------
    ShapeError
        ``M`` does not match the structure, or the structure has no fixed or no free block.

    Examples
    --------
    A performance channel ``m_PP = 1`` and a unit-bounded uncertainty ``|delta| <= 1`` that
    feeds it through ``m_PD m_DP = 1 * 0.5`` with ``m_DD = 0``: the worst performance is
    ``max |m_PP + m_PD delta m_DP| = 1 + 0.5 = 1.5`` (Def. 7.1), and ``mu`` of the uncertainty
    loop alone is ``|m_DD| = 0`` (robustly stable):

    >>> import numpy as np
    >>> from inferctl.robust import BlockStructure, full_block, skewed_mu
    >>> M = np.array([[1.0, 1.0], [0.5, 0.0]])        # rows/columns: [performance, uncertainty]
    >>> st = BlockStructure((full_block(1), full_block(1, fixed=True)))
    >>> s = skewed_mu(M, st)
    >>> round(float(s.upper[0]), 6), round(float(s.lower[0]), 6), s.robustly_stable
    (1.5, 1.5, True)
    """
    A = as_matrix_stack(M, structure)
    fixed, free = structure.indices(True), structure.indices(False)
    if not fixed or not free:
        raise ShapeError(
            f"skewed mu needs fixed (uncertainty) and free (performance) blocks, got "
            f"{structure.describe()}; mark uncertainty blocks with fixed=True, or use mu_bounds")
    opt = options or CentersOptions()
    nf = A.shape[0]
    sub_f = structure.sub(fixed, unfix=True)
    fr, fc = structure.row_index(fixed), structure.col_index(fixed)
    rs = mu_upper_bound(A[:, fr][:, :, fc], sub_f, opt)
    upper = np.full(nf, np.inf)
    basis = scaling_basis(structure)
    p = np.ones((nf, basis.q))
    stable = rs.value < 1.0
    idx = np.nonzero(stable)[0]
    if idx.size:
        sub_rs = MuUpperBound(rs.value[idx], tuple(d[idx] for d in rs.d_blocks), rs.params[idx],
                              rs.iterations[idx], rs.converged[idx], sub_f)
        p0, ok = _start(A[idx], structure, sub_rs)
        good = idx[ok]
        if good.size:
            res = solve_centers(A[good], structure, basis, p0[ok], opt)
            upper[good] = np.sqrt(res.t)
            p[good] = res.p
    d_blocks = d_from_params(p, structure, basis)
    scal = MuUpperBound(upper, d_blocks, p, np.zeros(nf, np.intp), np.ones(nf, bool),
                        structure.sub(range(structure.n_blocks), unfix=True))
    lower = _lower(A, structure, upper, rs.value, scal, n_iter)
    return SkewedMu(upper, np.minimum(lower, upper), rs.value, d_blocks, structure)


def _lower(A: CArray, st: BlockStructure, upper: Array, rs_up: Array, scal: MuUpperBound,
           n_iter: int) -> Array:
    """Lower bound from a fixed-block perturbation of the critically scaled matrix."""
    fixed, free = st.indices(True), st.indices(False)
    plain = st.sub(range(st.n_blocks), unfix=True)
    alpha = np.where(np.isfinite(upper) & (upper > 0), upper, np.maximum(rs_up, 1.0))
    # mu(M diag(I_P, alpha I_Delta)) = alpha at the skewed value: look for its worst Delta there
    # (the skewed scalings are optimal for the scaled matrix: start from its singular vectors)
    Ms = skew_columns(A, st, alpha)
    lb = mu_lower_bound(Ms, plain, start=scaled_singular_start(Ms, scal), n_iter=n_iter,
                        n_random=0)
    fr, fc = st.row_index(fixed), st.col_index(fixed)
    rs_lower = mu_lower_bound(A[:, fr][:, :, fc], st.sub(fixed, unfix=True), n_iter=n_iter,
                              n_random=0).value
    Qf = lb.perturbation[:, fc][:, :, fr]
    F, smin = close_fixed_blocks(A, st, Qf)
    perf = st.sub(free, unfix=True)
    val = mu_lower_bound(F, perf, n_iter=n_iter, n_random=0).value
    return np.asarray(np.where((smin <= 1e-13) | (rs_lower >= 1.0), np.inf, val))
