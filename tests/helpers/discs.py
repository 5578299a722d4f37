"""Disc sets with closed-form gammas for the validation tests (``tests/validate``).

``disc_result`` builds a :class:`~inferctl.validate.perturbation.GammaResult` of one block from
centres and radii (its consistent gamma is the farthest point ``|c| + rho``);
``gaussian_radius_factor`` is ``f(p) = sqrt(-ln(1 - p))``, the radius of a complex Gaussian
component at probability ``p`` in units of its standard deviation (``|e|^2 / sigma^2`` is
exponential: ``P(|e| <= f sigma) = 1 - exp(-f^2)``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from inferctl.validate.discs import farthest_modulus
from inferctl.validate.perturbation import DiscSet, GammaResult

__all__ = ["disc_result", "gaussian_radius_factor"]


def disc_result(name: str, freqs_hz: Sequence[float], centres, radii, *,
                block: str = "z") -> GammaResult:
    """One block's gamma result from disc centres and radii (one disc per line, or several)."""
    c = np.asarray(centres, dtype=complex).reshape(len(freqs_hz), -1)
    r = np.asarray(radii, dtype=float).reshape(c.shape)
    f = np.asarray(freqs_hz, dtype=float)
    discs = DiscSet(c, r, np.ones(f.size), np.zeros(f.size, dtype=bool))
    return GammaResult(block, name, 2 * np.pi * f, np.zeros(f.size), farthest_modulus(c, r),
                       np.ones(f.size), discs)


def gaussian_radius_factor(p: float) -> float:
    """``sqrt(-ln(1 - p))``."""
    return float(np.sqrt(-np.log(1.0 - p)))
