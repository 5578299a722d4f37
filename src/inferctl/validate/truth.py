r"""The twin's truth against the model set (beyond the thesis: only a twin knows its plant).

The exact linear FRF of the twin, mapped through the inverse dual-Youla map (6.15), gives the
true ``Delta_u(w)``, ``Delta_z(w)`` at any frequency.  They are compared with the nonparametric
bounds at the validation frequencies and with the parametric overbound on a finer grid.  Where
the truth exceeds a bound, the frequencies are grouped into bands; for the beam the expected
place is the weak nonlinear bracket (about 130-190 Hz, coupled to mode 5 at 185 Hz), where the
data's best linear approximation differs from the small-signal truth and no period-to-period
covariance can see the difference.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.lti.frd import FrequencyResponse
from inferctl.validate.youla import DeltaPair, DualYoula, delta_from_plant, youla_grid

__all__ = ["OutsideBand", "TruthFrf", "coverage", "outside_bands", "true_deltas"]

FArray = NDArray[np.float64]

TruthFrf = Callable[[NDArray[np.float64]], FrequencyResponse]
"""``truth(omega_rad_s) -> FrequencyResponse`` of the physical plant ``[Gz; Gy]`` (e.g. ``twin.frf``)."""


def true_deltas(dy: DualYoula, truth: TruthFrf, omega_rad_s: ArrayLike) -> DeltaPair:
    """Compute the true perturbations of ``truth`` on a grid (eq. 6.15), coordinates of ``dy``.

    Parameters
    ----------
    dy : DualYoula
        The parametrization (shaped for the identified model).
    truth : callable
        Exact FRF of the physical plant, ``truth(omega_rad_s)`` of shape (2, 1).
    omega_rad_s : array_like
        Grid in rad/s.

    Returns
    -------
    DeltaPair
    """
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    g = youla_grid(dy, w)
    G = truth(w)
    Gs = G if dy.shaping is None else dy.shaping.to_shaped(G)
    return delta_from_plant(g, Gs)


def coverage(true_abs: ArrayLike, bound: ArrayLike, *, rtol: float = 1e-9) -> float:
    """Fraction of points where ``|Delta_true| <= bound``.

    Parameters
    ----------
    true_abs, bound : array_like, shape (F,)
        True ``|Delta|`` and the bound.
    rtol : float
        Relative slack for rounding.

    Returns
    -------
    float
    """
    t = as_array(true_abs, "true_abs", ndim=1)
    b = as_array(bound, "bound", shape=t.shape, finite=False)
    return float(np.mean(t <= b * (1 + rtol))) if t.size else float("nan")


@dataclass(frozen=True)
class OutsideBand:
    """A frequency band where the truth exceeds a bound.

    Attributes
    ----------
    f_lo_hz, f_hi_hz : float
        First and last frequency of the band (Hz).
    n_points : int
        Points of the band that lie outside.
    max_ratio : float
        Largest ``|Delta_true| / bound`` in the band.
    """

    f_lo_hz: float
    f_hi_hz: float
    n_points: int
    max_ratio: float


def outside_bands(freqs_hz: ArrayLike, true_abs: ArrayLike, bound: ArrayLike, *,
                  merge_hz: float = 3.0, rtol: float = 1e-9) -> list[OutsideBand]:
    """Group the frequencies where the truth exceeds the bound into bands.

    Parameters
    ----------
    freqs_hz : array_like, shape (F,)
        Frequencies in Hz.
    true_abs, bound : array_like, shape (F,)
        True ``|Delta|`` and the bound.
    merge_hz : float
        Outside points closer than this to each other belong to one band.
    rtol : float
        Relative slack for rounding.

    Returns
    -------
    list of OutsideBand
    """
    f = as_array(freqs_hz, "freqs_hz", ndim=1)
    t = as_array(true_abs, "true_abs", shape=f.shape)
    b = as_array(bound, "bound", shape=f.shape, finite=False)
    order = np.argsort(f)
    f, t, b = f[order], t[order], b[order]
    out = np.flatnonzero(t > b * (1 + rtol))
    bands: list[OutsideBand] = []
    start = 0
    for k in range(1, out.size + 1):
        if k == out.size or f[out[k]] - f[out[k - 1]] > merge_hz:
            idx = out[start:k]
            with np.errstate(divide="ignore"):
                ratio = float(np.max(t[idx] / b[idx]))
            bands.append(OutsideBand(float(f[idx[0]]), float(f[idx[-1]]), int(idx.size), ratio))
            start = k
    return bands
