r"""The model set between the validation lines near lightly damped modes (issue 16, item 4).

The consistent ``gamma`` bounds ``|Delta|`` only at the excited lines.  A lightly damped mode of
the true plant makes ``|Delta|`` peak with the half-power bandwidth ``2 zeta f0``; at 103 Hz with
``zeta = 0.0012`` that is 0.25 Hz, against a 0.5 Hz line spacing, so the peak can fall between
two lines and rise far above both (the damping x0.15 variant: 1.77x above ``W_z``).

The argument (the Lorentzian shape of one pole pair, as in ``docs/validation.md`` Sec. 9):
near a resonance of damping ``zeta`` at ``f0`` (Hz),

.. math::

    |H(f)| = \frac{|H|_{\max}}{\sqrt{1 + ((f - f_p) / (\zeta f_0))^2}},

so a line at most ``d`` from the peak ``f_p`` sees at least ``|H|_max / F(d)`` with
``F(d) = sqrt(1 + (d / (zeta f0))^2)``.  A peak inside the interval between two lines
``f_i < f_p < f_{i+1}`` is at most ``d = (f_{i+1} - f_i) / 2`` from one of them, so

.. math::

    \max_{f_i \le f \le f_{i+1}} |\Delta(f)| \le F\!\left(\tfrac{f_{i+1} - f_i}{2}\right)
    \max(\gamma_i, \gamma_{i+1})

wherever ``|Delta|`` has that local shape.  The overbound is fitted to ``F gamma`` at both lines
of every interval near a mode of the identified model, with the model's damping divided by a
safety factor (the truth's damping is not known; a factor 2 by default) and a frequency window
of a few per cent around the model's mode (the truth's mode is not exactly the model's).  Below
30 Hz the dense data set's 0.05 Hz lines make ``F`` ~ 1; the price elsewhere is a higher
``|W|`` over a few lines at each light resonance.  It is an argument from a shape, not from
data: the twin's fine-grid check (10 points per interval) measures it.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError

__all__ = ["BetweenLines", "Resonance", "between_line_factor", "model_resonances"]

FArray = NDArray[np.float64]


@dataclass(frozen=True)
class Resonance:
    """A pole pair of a model as a second-order mode.

    Attributes
    ----------
    f0_hz : float
        Undamped natural frequency ``|s| / (2 pi)`` of the s-plane equivalent pole (Hz).
    zeta : float
        Damping ratio ``-Re(s) / |s|``.
    """

    f0_hz: float
    zeta: float


@dataclass(frozen=True, eq=False)
class BetweenLines:
    """Per-line factors ``F >= 1`` that make a fit to ``F gamma`` cover the peaks between lines.

    Attributes
    ----------
    freqs_hz : ndarray
        The lines (Hz), ascending.
    factor : ndarray
        ``F`` per line (1 away from the light modes).
    resonances : tuple of Resonance
        The model's modes used.
    zeta_safety : float
        The model's damping is multiplied by this (``<= 1``) in ``F``.
    """

    freqs_hz: FArray
    factor: FArray
    resonances: tuple[Resonance, ...]
    zeta_safety: float

    @property
    def n_inflated(self) -> int:
        """Lines with ``F > 1 + 1e-9``."""
        return int(np.sum(self.factor > 1.0 + 1e-9))


def model_resonances(model: control.StateSpace, *, f_min_hz: float, f_max_hz: float,
                     zeta_max: float = 0.05) -> tuple[Resonance, ...]:
    """Lightly damped pole pairs of a discrete-time model (s-plane equivalents ``ln(z) / ts``).

    Parameters
    ----------
    model : control.StateSpace
        Discrete-time model.
    f_min_hz, f_max_hz : float
        Frequency range of the modes kept (Hz).
    zeta_max : float
        Largest damping ratio kept.

    Returns
    -------
    tuple of Resonance
        Sorted by frequency, one per conjugate pair.
    """
    ts = float(model.dt) if model.dt not in (None, True) else 0.0
    if ts <= 0:
        raise DataError("model_resonances needs a discrete-time model with a numeric time step")
    p = np.linalg.eigvals(np.asarray(model.A, dtype=float))
    p = p[(np.imag(p) > 0) & (np.abs(p) > 0)]
    s = np.log(p.astype(complex)) / ts
    f0 = np.abs(s) / (2 * np.pi)
    zeta = -np.real(s) / np.abs(s)
    keep = (f0 >= f_min_hz) & (f0 <= f_max_hz) & (zeta < zeta_max) & (zeta > 0)
    order = np.argsort(f0[keep])
    return tuple(Resonance(float(f), float(z)) for f, z in zip(f0[keep][order], zeta[keep][order],
                                                               strict=True))


def between_line_factor(freqs_hz: FArray, resonances: tuple[Resonance, ...], *,
                        zeta_safety: float = 0.5, window_rel: float = 0.03) -> BetweenLines:
    """``F`` per line: the Lorentzian bound of a peak between two lines near each mode.

    Parameters
    ----------
    freqs_hz : ndarray
        The validation lines (Hz), strictly ascending.
    resonances : tuple of Resonance
        The model's light modes (:func:`model_resonances`).
    zeta_safety : float
        In ``(0, 1]``: the damping used is ``zeta_safety`` times the model's.
    window_rel : float
        Intervals whose midpoint lies within ``window_rel f0`` (or within two intervals) of a
        mode get the factor.

    Returns
    -------
    BetweenLines
        ``F_i`` is the largest factor of the intervals that line ``i`` bounds.
    """
    f = np.asarray(freqs_hz, dtype=float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0):
        raise DataError("between_line_factor needs at least two strictly ascending lines (Hz)")
    if not 0 < zeta_safety <= 1:
        raise DataError(f"zeta_safety must lie in (0, 1], got {zeta_safety}")
    width = np.diff(f)
    mid = 0.5 * (f[:-1] + f[1:])
    f_int = np.ones(width.size)
    for r in resonances:
        near = np.abs(mid - r.f0_hz) <= np.maximum(window_rel * r.f0_hz, 2 * width)
        half_bw = zeta_safety * r.zeta * r.f0_hz
        f_int[near] = np.maximum(f_int[near], np.sqrt(1.0 + (0.5 * width[near] / half_bw) ** 2))
    factor = np.ones(f.size)
    factor[:-1] = np.maximum(factor[:-1], f_int)
    factor[1:] = np.maximum(factor[1:], f_int)
    return BetweenLines(f, factor, resonances, float(zeta_safety))
