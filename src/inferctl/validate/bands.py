r"""Model-set bands in Bode diagrams (thesis App. B, Fig. 6.10-6.12).

At each frequency the factors of the model set (6.52) are discs: ``Nz + Delta_z`` (radius
``gamma_z``), ``Ny + Dk Delta_u`` (radius ``|Dk| gamma_u``), ``D - Nk Delta_u`` (radius
``|Nk| gamma_u``).  Their magnitude and phase ranges are eq. (B.4)-(B.7).  The plants
``Gz = (Nz + Delta_z) / (D - Nk Delta_u)`` and ``Gy = (Ny + Dk Delta_u) / (D - Nk Delta_u)``:

* App. B: product (B.19)-(B.26) of the numerator set and the inverted denominator set
  (B.36, B.37), treating numerator and denominator as independent;
* exact: ``Gy`` is a Moebius map of the single disc ``|Delta_u| <= gamma_u``, whose image is a
  disc (eq. in :func:`moebius_disc`); ``Gz`` is the product of two *independent* discs, whose
  magnitude and phase ranges are exactly those of App. B (so the two coincide for ``Gz``; for
  ``Gy`` App. B is conservative because the same ``Delta_u`` enters above and below).

Phases are in rad, continuous along frequency (the nominal's unwrapped phase plus offsets);
``nan`` marks an unbounded phase (the disc covers the origin) and ``inf`` an unbounded magnitude.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.validate.youla import YoulaGrid

__all__ = ["Band", "ModelSetBands", "disc_band", "inverse_band", "model_set_bands", "moebius_disc",
           "product_band"]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]


@dataclass(frozen=True)
class Band:
    """Magnitude and phase ranges of a set per frequency (phase in rad, continuous).

    Attributes
    ----------
    mag_min, mag_max : ndarray
        Range of ``|G|`` (``mag_max = inf`` if unbounded).
    phase_min, phase_max : ndarray
        Range of ``arg G`` (``nan`` if the set surrounds the origin).
    nominal : ndarray
        The nominal value (complex).
    """

    mag_min: FArray
    mag_max: FArray
    phase_min: FArray
    phase_max: FArray
    nominal: CArray

    def scaled(self, s: CArray) -> Band:
        """Return the band of the set divided by nonzero complex numbers ``s`` (e.g. ``alpha W1``)."""
        a = np.abs(s)
        return Band(self.mag_min / a, self.mag_max / a, self.phase_min - np.angle(s),
                    self.phase_max - np.angle(s), self.nominal / s)


def _wrap(x: FArray) -> FArray:
    return np.asarray((x + np.pi) % (2 * np.pi) - np.pi)


def _phase_ref(nominal: CArray) -> FArray:
    return np.asarray(np.unwrap(np.angle(nominal)))


def disc_band(centre: ArrayLike, radius: ArrayLike, nominal: ArrayLike | None = None) -> Band:
    """Magnitude/phase range of discs ``|G - centre| <= radius`` (eq. B.4-B.7).

    Parameters
    ----------
    centre : array_like, shape (F,)
        Disc centres (complex).
    radius : array_like, shape (F,)
        Radii.
    nominal : array_like, shape (F,), optional
        Fixes the phase branch (default the centre): phases are reported around the nominal's
        unwrapped phase.

    Returns
    -------
    Band
    """
    c = as_array(centre, "centre", ndim=1, dtype=complex)
    r = as_array(radius, "radius", shape=c.shape)
    nom = c if nominal is None else as_array(nominal, "nominal", shape=c.shape, dtype=complex)
    m = np.abs(c)
    covers = r >= m
    ref = _phase_ref(nom)
    mid = ref + _wrap(np.angle(c) - np.angle(nom))
    half = np.arcsin(np.clip(r / np.where(m > 0, m, 1.0), 0.0, 1.0))
    return Band(np.maximum(m - r, 0.0), m + r, np.where(covers, np.nan, mid - half),
                np.where(covers, np.nan, mid + half), nom)


def product_band(a: Band, b: Band) -> Band:
    """Range of ``g h`` for independent ``g`` in ``a``, ``h`` in ``b`` (eq. B.19-B.26).

    Parameters
    ----------
    a, b : Band
        The factors' bands.

    Returns
    -------
    Band
    """
    return Band(a.mag_min * b.mag_min, a.mag_max * b.mag_max, a.phase_min + b.phase_min,
                a.phase_max + b.phase_max, a.nominal * b.nominal)


def inverse_band(d: Band) -> Band:
    """Range of ``1 / g`` for ``g`` in ``d`` (eq. B.30-B.37).

    Parameters
    ----------
    d : Band
        Band of the set to invert (``mag_max = inf`` where ``d`` covers the origin).

    Returns
    -------
    Band
    """
    with np.errstate(divide="ignore"):
        return Band(1.0 / d.mag_max, np.where(d.mag_min > 0, 1.0 / d.mag_min, np.inf),
                    -d.phase_max, -d.phase_min, 1.0 / d.nominal)


def moebius_disc(A: CArray, B: CArray, C: CArray, D: CArray) -> tuple[CArray, FArray, NDArray[np.bool_]]:
    """Image of the unit disc ``|u| <= 1`` under ``(A + B u) / (C + D u)``.

    For ``|C| > |D|`` (the pole ``-C/D`` outside the disc) the image is the disc with centre
    ``(A conj(C) - B conj(D)) / (|C|^2 - |D|^2)`` and radius ``|A D - B C| / (|C|^2 - |D|^2)``
    (write the map as ``B/D + (A - B C / D) / (C + D u)`` and invert the disc ``C + D u``).

    Parameters
    ----------
    A, B, C, D : ndarray, shape (F,)
        Coefficients of the map per frequency.

    Returns
    -------
    centre, radius : ndarray
        The image disc (meaningful where ``bounded``).
    bounded : ndarray of bool
        ``|C| > |D|``; elsewhere the image is unbounded (half-plane or disc exterior).
    """
    den = np.abs(C) ** 2 - np.abs(D) ** 2
    bounded = den > 0
    safe = np.where(bounded, den, 1.0)
    return (A * np.conj(C) - B * np.conj(D)) / safe, np.abs(A * D - B * C) / safe, bounded


@dataclass(frozen=True, eq=False)
class ModelSetBands:
    """Bands of the model set on a grid (Fig. 6.10-6.12).

    Attributes
    ----------
    freqs_hz : ndarray
        Grid in Hz.
    factors : dict of str to Band
        ``"Nz"``, ``"Ny"``, ``"D"`` (coordinates of the parametrization), eq. (6.52).
    appendix_b : dict of str to Band
        ``"Gz"``, ``"Gy"`` by App. B (physical coordinates if the parametrization is shaped).
    exact : dict of str to Band
        ``"Gz"``, ``"Gy"`` exactly (Moebius image for ``Gy``).
    """

    freqs_hz: FArray
    factors: dict[str, Band]
    appendix_b: dict[str, Band]
    exact: dict[str, Band]


def model_set_bands(grid: YoulaGrid, gamma_u: ArrayLike, gamma_z: ArrayLike) -> ModelSetBands:
    """Bands of ``Nz, Ny, D`` and ``Gz, Gy`` for the perturbation bounds ``gamma_u, gamma_z``.

    Parameters
    ----------
    grid : YoulaGrid
        The parametrization on the grid of the bounds.
    gamma_u, gamma_z : array_like, shape (F,)
        Bounds on ``|Delta_u|``, ``|Delta_z|`` (nonparametric gammas or ``|W(omega)|``).

    Returns
    -------
    ModelSetBands
        ``Gz``, ``Gy`` in physical coordinates when ``grid.shaping`` is set.
    """
    n = grid.omega_rad_s.size
    gu = as_array(gamma_u, "gamma_u", shape=(n,))
    gz = as_array(gamma_z, "gamma_z", shape=(n,))
    nz = disc_band(grid.Nz, gz)
    ny = disc_band(grid.Ny, np.abs(grid.Dk) * gu)
    dd = disc_band(grid.D, np.abs(grid.Nk) * gu)
    inv_d = inverse_band(dd)
    app = {"Gz": product_band(nz, inv_d), "Gy": product_band(ny, inv_d)}
    # exact: 1/D over the disc is a Moebius image; Gz = (Nz disc) x (1/D disc), independent
    ones, zeros = np.ones(n, complex), np.zeros(n, complex)
    ci, ri, bi = moebius_disc(ones, zeros, grid.D, -grid.Nk * gu)
    inv_exact = _bounded_band(ci, ri, bi, 1.0 / grid.D)
    cy, ry, by = moebius_disc(grid.Ny, grid.Dk * gu, grid.D, -grid.Nk * gu)
    exact = {"Gz": product_band(nz, inv_exact), "Gy": _bounded_band(cy, ry, by, grid.Ny / grid.D)}
    if grid.shaping is not None:
        sz, sy = grid.shaping[:, 0], grid.shaping[:, 1]
        app = {"Gz": app["Gz"].scaled(sz), "Gy": app["Gy"].scaled(sy)}
        exact = {"Gz": exact["Gz"].scaled(sz), "Gy": exact["Gy"].scaled(sy)}
    return ModelSetBands(grid.freqs_hz, {"Nz": nz, "Ny": ny, "D": dd}, app, exact)


def _bounded_band(c: CArray, r: FArray, bounded: NDArray[np.bool_], nominal: CArray) -> Band:
    b = disc_band(np.where(bounded, c, nominal), np.where(bounded, r, 0.0), nominal)
    return Band(np.where(bounded, b.mag_min, 0.0), np.where(bounded, b.mag_max, np.inf),
                np.where(bounded, b.phase_min, np.nan), np.where(bounded, b.phase_max, np.nan),
                nominal)
