"""Upper and lower bounds of the structured singular value together, with the gap per frequency.

:func:`mu_bounds` runs the D-scaled upper bound (:mod:`inferctl.robust.mu_upper`) and starts the
power iteration (:mod:`inferctl.robust.mu_lower`) from the singular vectors of the optimally
scaled matrix, which is where the lower bound is tight when the upper bound is (Packard & Doyle
1993, Sec. 9).  ``gap = upper / lower - 1`` says per frequency how far the bounds are apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure, as_matrix_stack
from inferctl.robust.centers import CentersOptions
from inferctl.robust.mu_lower import MuLowerBound, mu_lower_bound
from inferctl.robust.mu_upper import MuUpperBound, mu_upper_bound

__all__ = ["MuBounds", "mu_bounds", "scaled_singular_start"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class MuBounds:
    """Both bounds of ``mu`` per frequency.

    Attributes
    ----------
    upper : MuUpperBound
        D-scaled upper bound (with the optimal scalings).
    lower : MuLowerBound
        Power-iteration lower bound (with the destabilizing direction).
    """

    upper: MuUpperBound
    lower: MuLowerBound

    @property
    def gap(self) -> Array:
        """``upper / lower - 1`` per frequency (``inf`` where the lower bound is 0)."""
        lo = self.lower.value
        up = self.upper.value
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.where(lo > 0, up / np.where(lo > 0, lo, 1.0) - 1.0, np.where(up > 0, np.inf, 0.0))
        return np.asarray(g)


def scaled_singular_start(M: CArray, up: MuUpperBound) -> tuple[CArray, CArray]:
    """Power-iteration start ``(b, w) = (D_R^{-1} v, D_R v)`` from the scaled matrix's top ``v``.

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    up : MuUpperBound
        Upper bound with its scalings.

    Returns
    -------
    (ndarray, ndarray)
        Start vectors, both ``(n_freq, n_w)``.
    """
    DL, DR = up.scaling_matrices()
    B = DL @ M @ np.linalg.inv(DR)
    _, _, Vh = np.linalg.svd(B)
    v = np.conj(Vh[:, 0, :])
    b = np.asarray(np.linalg.solve(DR, v[..., None])[..., 0], dtype=complex)
    return b, np.asarray(np.einsum("fij,fj->fi", DR, v), dtype=complex)


def mu_bounds(
    M: object,
    structure: BlockStructure,
    options: CentersOptions | None = None,
    *,
    n_iter: int = 60,
) -> MuBounds:
    """Upper and lower bound of ``mu_Delta(M)`` per frequency (thesis Def. 3.2, eq. (3.8)).

    Parameters
    ----------
    M : array_like, shape (n_z, n_w) or (n_freq, n_z, n_w), or FrequencyResponse
        Matrices, frequency first.
    structure : BlockStructure
        Block structure (fixed marks ignored: this is plain ``mu``).
    options : CentersOptions, optional
        Options of the upper bound.
    n_iter : int
        Power-iteration sweeps per start.

    Returns
    -------
    MuBounds

    Raises
    ------
    ShapeError
        ``M`` does not match the structure.

    Examples
    --------
    Two scalar blocks on ``M = [[0, 4], [1, 0]]``: ``det(I - M diag(d1, d2)) = 1 - 4 d1 d2``, so
    the smallest destabilizing ``|d1| = |d2|`` is ``1/2`` and ``mu = 2`` exactly, half of
    ``sigma_max(M) = 4`` (the bound for one full block).  Both bounds attain it:

    >>> import numpy as np
    >>> from inferctl.robust import BlockStructure, full_block, mu_bounds
    >>> M = np.array([[0.0, 4.0], [1.0, 0.0]])
    >>> b = mu_bounds(M, BlockStructure((full_block(1), full_block(1))))
    >>> round(float(b.upper.value[0]), 6), round(float(b.lower.value[0]), 6)
    (2.0, 2.0)
    >>> bool(b.gap[0] < 1e-6)
    True
    """
    st = structure.sub(range(structure.n_blocks), unfix=True)
    A = as_matrix_stack(M, st)
    up = mu_upper_bound(A, st, options)
    lo = mu_lower_bound(A, st, start=scaled_singular_start(A, up), n_iter=n_iter)
    return MuBounds(up, lo)
