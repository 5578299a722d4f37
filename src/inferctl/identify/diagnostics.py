"""Equi-ripple diagnostics of a minimax fit (thesis Sec. 4.5.3, Fig. 4.16).

For complex data fitted with ``n_par`` real parameters the minimax error has at most
``n_par + 1`` extremal points (Caratheodory), exactly that many only in the real Haar case;
the fit reports the ``n_par + 1`` largest local maxima of ``sigma_k`` and how many lie
within 1 % of the maximum (``docs/identification.md``, Sec. "Equi-ripple diagnostics").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["equiripple", "local_maxima"]

#: Relative band below the maximum in which a local maximum counts as equi-ripple.
_EQUIRIPPLE_BAND = 0.99


def local_maxima(sigma: ArrayLike) -> NDArray[np.intp]:
    """Return the indices of the local maxima of a sequence (end points included).

    Parameters
    ----------
    sigma : array_like, shape (N,)
        Sequence (e.g. ``sigma_k`` on the grid).

    Returns
    -------
    ndarray of int
        Indices ``k`` with ``sigma[k-1] <= sigma[k] > sigma[k+1]``.
    """
    s = np.asarray(sigma, dtype=float)
    if s.size < 2:
        return np.arange(s.size)
    left = np.concatenate([[True], s[1:] >= s[:-1]])
    right = np.concatenate([s[:-1] > s[1:], [True]])
    return np.flatnonzero(left & right)


def equiripple(sigma: NDArray, n_points: int) -> tuple[NDArray[np.intp], int]:
    """Largest local maxima of ``sigma`` and how many are within 1 % of the maximum.

    Parameters
    ----------
    sigma : ndarray, shape (N,)
        Error per grid point.
    n_points : int
        Number of local maxima to return (``n_par + 1``).

    Returns
    -------
    indices : ndarray of int
        Grid indices of the ``n_points`` largest local maxima, ascending.
    n_within_1pct : int
        Number of local maxima ``>= 0.99 max(sigma)``.
    """
    lm = local_maxima(sigma)
    order = lm[np.argsort(sigma[lm])[::-1]]
    top = order[:n_points]
    n1 = int(np.sum(sigma[lm] >= _EQUIRIPPLE_BAND * np.max(sigma)))
    return np.sort(top), n1
