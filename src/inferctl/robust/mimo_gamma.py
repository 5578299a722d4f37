r"""The consistent gamma of a full MIMO block as a skewed structured singular value (issue 20 item 5).

For the consistent set of :func:`inferctl.validate.mimo_consistent.mimo_ellipsoid` (an
ellipsoid of ``Delta``, ``rows x cols``) contained in ``{Delta_hat + P Xi Q : ||vec Xi|| <= 1}``
(:meth:`~inferctl.validate.mimo_consistent.MimoEllipsoid.kronecker_containment`), the largest
``||Delta||_2`` is the skewed mu (Def. 7.1, eq. 7.5) of

    M = [[Delta_hat, P], [Q, 0]]     structure [Delta_P: full rows x cols, free;
                                                Xi: full cols x rows (n_w x n_z = rows x cols), fixed],

because ``F_u(M, Xi) = Delta_hat + P Xi Q`` and the maximizing ``Xi`` is rank one (Frobenius ball
and spectral ball give the same maximum; docstring of :mod:`inferctl.validate.mimo_consistent`).
Two full blocks: the D-scaled upper bound (one scalar ``d`` per block, times identities of the
block's sizes) equals mu (Packard and Doyle 1993, ``2 S + F <= 3``), and the power-iteration lower
bound of :func:`~inferctl.robust.skewed.skewed_mu` meets it.  For a single full block (no
noise, ``P = 0``) mu is ``sigma_max(Delta_hat)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.mimo_analysis import balance_blocks
from inferctl.robust.skewed import skewed_mu
from inferctl.validate.mimo_consistent import MimoEllipsoid

__all__ = ["MimoGammaResult", "mimo_consistent_gamma"]

FArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MimoGammaResult:
    """Consistent gamma of one full block on one data set.

    Attributes
    ----------
    ellipsoid : MimoEllipsoid
        The consistent set.
    upper : ndarray, shape (F,)
        Certified ``max ||Delta||_2`` over the (Kronecker-enlarged) set: the consistent gamma
        to overbound.
    lower : ndarray, shape (F,)
        Largest ``||Delta||_2`` of an explicit consistent ``Delta`` (ascent on the true set, or
        the SSV's power iteration when the containment is exact).
    ssv_lower : ndarray, shape (F,)
        Power-iteration lower bound of the skewed mu (on the enlarged set).
    kron_loss : ndarray, shape (F,)
        ``sqrt(t)`` of the containment (1: exact).
    structure : str
        The SSV structure.
    """

    ellipsoid: MimoEllipsoid
    upper: FArray
    lower: FArray
    ssv_lower: FArray
    kron_loss: FArray
    structure: str

    @property
    def omega_rad_s(self) -> FArray:
        """Grid in rad/s."""
        return self.ellipsoid.omega_rad_s

    @property
    def gap(self) -> FArray:
        """``upper / lower - 1`` per frequency."""
        return np.asarray(self.upper / np.maximum(self.lower, 1e-300) - 1.0)


def mimo_consistent_gamma(ellipsoid: MimoEllipsoid) -> MimoGammaResult:
    """``max ||Delta||_2`` over a consistent set, bracketed by the skewed mu (module docstring).

    Parameters
    ----------
    ellipsoid : MimoEllipsoid
        From :func:`~inferctl.validate.mimo_consistent.mimo_ellipsoid`.

    Returns
    -------
    MimoGammaResult
    """
    center = ellipsoid.center
    F, r, c = center.shape
    P, Q, loss = ellipsoid.kronecker_containment()
    M = np.zeros((F, r + c, c + r), dtype=complex)
    M[:, :r, :c] = center
    M[:, :r, c:] = P
    M[:, r:, :c] = Q
    st = BlockStructure((full_block(r, c), full_block(c, r, fixed=True)))
    s = skewed_mu(balance_blocks(M, st), st)
    exact = loss <= 1 + 1e-9
    lower = np.where(exact, np.maximum(ellipsoid.lower, s.lower), ellipsoid.lower)
    upper = np.maximum(s.upper, lower)
    return MimoGammaResult(ellipsoid, np.asarray(upper), np.asarray(lower), np.asarray(s.lower),
                           np.asarray(loss), st.describe())
