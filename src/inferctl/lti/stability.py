"""Pole-based stability: the one stability result of the package (thesis Def. 3.1, Prop. 3.1).

:func:`stability_of_matrix` tests a state matrix in a time base (continuous: open left
half-plane; discrete: open unit disc, both by a required margin) and returns a
:class:`StabilityResult`; :func:`inferctl.lti.ssops.system_stability` and
:func:`inferctl.lti.ssops.is_stable` do the same for a system, and
:func:`inferctl.lti.lft.internal_stability` for an interconnection ``F_l(P, K)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.lti.timebase import Discrete, TimeBase

__all__ = ["StabilityResult", "stability_of_matrix"]


@dataclass(frozen=True, eq=False)
class StabilityResult:
    """Eigenvalue test of a state matrix (thesis Def. 3.1, Prop. 3.1): the one stability result.

    Returned by :func:`stability`, :func:`stability_of_matrix` and
    :func:`inferctl.lti.lft.internal_stability` (poles of the interconnection).

    Attributes
    ----------
    stable : bool
        All poles strictly inside the stability region by more than ``required_margin``.
    poles : ndarray of complex
        Eigenvalues of the state matrix (s-plane in 1/s, or z-plane).
    max_real_part : float
        Largest real part of the poles (``-inf`` without states).
    spectral_radius : float
        Largest modulus of the poles (0 without states).
    stability_margin : float
        Distance to the stability boundary: ``-max_real_part`` (continuous, 1/s) or
        ``1 - spectral_radius`` (discrete); ``> required_margin`` iff stable, ``inf`` without
        states.
    worst_pole : complex
        The pole that sets ``stability_margin`` (``nan`` without states).
    timebase : Continuous or Discrete
        Time base the test refers to.
    required_margin : float
        Margin asked for: stable iff ``stability_margin > required_margin``.
    """

    stable: bool
    poles: NDArray[np.complex128]
    max_real_part: float
    spectral_radius: float
    stability_margin: float
    worst_pole: complex
    timebase: TimeBase
    required_margin: float

    def __bool__(self) -> bool:
        return self.stable


def stability_of_matrix(
    A: NDArray[np.float64], timebase: TimeBase, *, margin: float = 1e-9
) -> StabilityResult:
    """Stability of a state matrix in the given time base.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix (may be empty).
    timebase : Continuous or Discrete
        Continuous: stable iff ``max Re(p) < -margin``; discrete: iff ``max |p| < 1 - margin``.
    margin : float
        Required stability margin.

    Returns
    -------
    StabilityResult
        Poles, figures of merit and the verdict.
    """
    A = np.asarray(A, dtype=float)
    poles = (np.linalg.eigvals(A) if A.size else np.zeros(0)).astype(complex)
    disc = isinstance(timebase, Discrete)
    if poles.size == 0:
        return StabilityResult(True, poles, -np.inf, 0.0, np.inf, complex("nan"), timebase,
                               float(margin))
    mr = float(np.max(poles.real))
    rho = float(np.max(np.abs(poles)))
    k = int(np.argmax(np.abs(poles))) if disc else int(np.argmax(poles.real))
    dist = 1.0 - rho if disc else -mr
    return StabilityResult(bool(dist > margin), poles, mr, rho, dist, complex(poles[k]), timebase,
                           float(margin))
