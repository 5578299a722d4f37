"""Upper bound of the structured singular value by optimal D-scaling (thesis Def. 3.2, eq. (3.8)).

``mu_Delta(M) <= inf_D sigma_max(D_L M D_R^{-1})`` over the scalings that commute with the
structure; the bound is exact for structures with ``2 S + F <= 3`` (Packard & Doyle 1993,
Thm 9.?: one repeated scalar and one full block, or up to three full blocks).  The infimum is
computed per frequency, all frequencies at once: Osborne balancing as the start
(:func:`inferctl.robust.scalings.osborne_start`), then the method of centers on the
generalized-eigenvalue form (:mod:`inferctl.robust.centers`).  The optimal ``D`` is returned per
frequency for D-K iteration (eq. (7.4)).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure, as_matrix_stack
from inferctl.robust.centers import CentersOptions, solve_centers
from inferctl.robust.scalings import (
    ScalingBasis,
    d_from_params,
    osborne_start,
    scaling_basis,
    scaling_matrices,
)

__all__ = ["MuUpperBound", "mu_upper_bound"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class MuUpperBound:
    """D-scaled upper bound per frequency.

    Attributes
    ----------
    value : ndarray, shape (n_freq,)
        ``sigma_max(D_L M D_R^{-1})`` at the returned scalings (a certified upper bound).
    d_blocks : tuple of ndarray
        Optimal scalings per block, ``(n_freq, s_j, s_j)`` (``s_j = 1`` for a full block),
        normalized so that the first free full block has ``d = 1``.
    params : ndarray, shape (n_freq, q)
        The parameters of ``X = D^H D`` (see :mod:`inferctl.robust.scalings`).
    iterations : ndarray of int, shape (n_freq,)
        Level updates of the method of centers.
    converged : ndarray of bool, shape (n_freq,)
        Relative level gap below the tolerance.
    structure : BlockStructure
        The structure used.
    """

    value: Array
    d_blocks: tuple[CArray, ...]
    params: Array
    iterations: NDArray[np.intp]
    converged: NDArray[np.bool_]
    structure: BlockStructure = field(repr=False)

    def scaling_matrices(self) -> tuple[CArray, CArray]:
        """Return ``(D_L, D_R)``, ``(n_freq, n_z, n_z)`` and ``(n_freq, n_w, n_w)``."""
        return scaling_matrices(self.structure, self.d_blocks)

    @property
    def peak(self) -> float:
        """Largest value over the grid."""
        return float(np.max(self.value))


def _solve(M: CArray, structure: BlockStructure, basis: ScalingBasis, p0: Array,
           options: CentersOptions) -> MuUpperBound:
    res = solve_centers(M, structure, basis, p0, options)
    val = np.sqrt(np.maximum(res.t, 0.0))
    return MuUpperBound(val, d_from_params(res.p, structure, basis), res.p, res.outer,
                        res.converged, structure)


def mu_upper_bound(
    M: object,
    structure: BlockStructure,
    options: CentersOptions | None = None,
) -> MuUpperBound:
    """Optimal D-scaled upper bound of ``mu_Delta(M)`` per frequency (eq. (3.8), (3.9)).

    Parameters
    ----------
    M : array_like, shape (n_z, n_w) or (n_freq, n_z, n_w), or FrequencyResponse
        Matrices, frequency first.
    structure : BlockStructure
        Block structure; fixed marks are ignored here (see :func:`inferctl.robust.skewed`).
    options : CentersOptions, optional
        Tolerances and bounds of the method of centers.

    Returns
    -------
    MuUpperBound

    Raises
    ------
    ShapeError
        ``M`` does not match the structure.
    DataError
        ``M`` has NaN or inf.
    """
    st = structure.sub(range(structure.n_blocks), unfix=True)
    A = as_matrix_stack(M, st)
    basis = scaling_basis(st)
    p0 = osborne_start(A, st, basis)
    return _solve(A, st, basis, p0, options or CentersOptions())
