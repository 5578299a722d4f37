"""Analytical Euler-Bernoulli free-free beam (thesis Sec. 2.3, eq. (2.15)-(2.20)).

The lateral deflection ``w(x, t)`` of a uniform beam with free ends obeys the
Euler-Bernoulli equation (2.15).  Separation of variables (2.16)-(2.17) gives the
eigenvalue problem whose non-trivial solutions are the mode shapes ``W_r(x)`` with
eigenfrequencies ``omega_r = (beta_r L)^2 / L^2 * sqrt(EI / m)``, where ``beta_r L``
are the positive roots of the free-free frequency equation
``cos(beta L) cosh(beta L) = 1``.  The two rigid-body modes (translation and
rotation) have ``omega = 0``.  The deflection is the modal sum (2.18) and the
transfer function from a point force at ``x_a`` to the deflection at ``x_s`` is the
modal sum (2.20), here with optional modal (proportional) damping.

All mode shapes are mass-normalized: ``int_0^L m W_r(x) W_q(x) dx = delta_rq`` with
``m = rho * A`` the mass per unit length (kg/m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from inferctl._checks import as_array, as_positive_float
from inferctl.errors import ConvergenceError, DataError

__all__ = [
    "STEEL",
    "Beam",
    "BeamGeometry",
    "Material",
    "eigenfrequencies_hz",
    "free_free_roots",
    "modal_frf",
    "mode_shapes",
]


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Parameters
    ----------
    youngs_modulus_pa : float
        Young's modulus ``E`` in Pa (steel: about 210 GPa).
    density_kg_m3 : float
        Mass density ``rho`` in kg/m^3 (steel: about 7850 kg/m^3).
    """

    youngs_modulus_pa: float = 210e9
    density_kg_m3: float = 7850.0

    def __post_init__(self) -> None:
        as_positive_float(self.youngs_modulus_pa, "youngs_modulus_pa")
        as_positive_float(self.density_kg_m3, "density_kg_m3")


STEEL = Material()
"""Structural steel, E = 210 GPa, rho = 7850 kg/m^3 (thesis Sec. 2.1: a steel beam)."""


@dataclass(frozen=True)
class BeamGeometry:
    """Rectangular beam bending in the plane of its thickness.

    Defaults are the thesis setup (Sec. 2.1): 500 mm x 20 mm x 2 mm.

    Parameters
    ----------
    length_m, width_m, thickness_m : float
        Dimensions in m; bending happens about the width axis, so the second
        moment of area is ``I = width * thickness^3 / 12``.
    """

    length_m: float = 0.500
    width_m: float = 0.020
    thickness_m: float = 0.002

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "thickness_m"):
            as_positive_float(getattr(self, name), name)

    @property
    def area_m2(self) -> float:
        """Cross-sectional area ``A`` in m^2."""
        return self.width_m * self.thickness_m

    @property
    def second_moment_m4(self) -> float:
        """Second moment of area ``I = b h^3 / 12`` in m^4."""
        return self.width_m * self.thickness_m**3 / 12.0


@dataclass(frozen=True)
class Beam:
    """A uniform beam: geometry plus material.

    Parameters
    ----------
    geometry : BeamGeometry
    material : Material
    """

    geometry: BeamGeometry = BeamGeometry()
    material: Material = STEEL

    @property
    def length_m(self) -> float:
        """Length ``L`` in m."""
        return self.geometry.length_m

    @property
    def bending_stiffness_nm2(self) -> float:
        """Bending stiffness ``EI`` in N m^2."""
        return self.material.youngs_modulus_pa * self.geometry.second_moment_m4

    @property
    def mass_per_length_kg_m(self) -> float:
        """Mass per unit length ``m = rho A`` in kg/m."""
        return self.material.density_kg_m3 * self.geometry.area_m2

    @property
    def mass_kg(self) -> float:
        """Total mass in kg."""
        return self.mass_per_length_kg_m * self.length_m


def free_free_roots(n: int, *, xtol: float = 1e-15, max_iter: int = 200) -> NDArray[np.float64]:
    """Return the first ``n`` positive roots ``beta_r L`` of ``cos(x) cosh(x) = 1``.

    The equation is solved in the equivalent, well-scaled form
    ``cos(x) - 1/cosh(x) = 0``; root ``r`` (1-based) lies within ``pi/4`` of its
    asymptote ``(2r + 1) pi / 2``, where the left side changes sign, so a bracketed
    Brent search with at most ``max_iter`` iterations finds it to machine precision.

    Parameters
    ----------
    n : int
        Number of flexible-mode roots (>= 0).
    xtol : float
        Absolute tolerance of the root finder.
    max_iter : int
        Iteration bound per root.

    Returns
    -------
    ndarray, shape (n,)
        ``4.7300407..., 7.8532046..., 10.9956078..., 14.1371655..., ...``

    Raises
    ------
    DataError
        If ``n`` is negative.
    ConvergenceError
        If a root is not found within ``max_iter`` iterations.
    """
    if int(n) != n or n < 0:
        raise DataError(f"n must be a non-negative integer, got {n!r}")

    def f(x: float) -> float:
        return math.cos(x) - 1.0 / math.cosh(x) if x < 700 else math.cos(x)

    out = np.empty(int(n))
    for r in range(1, int(n) + 1):
        mid = (2 * r + 1) * math.pi / 2
        lo, hi = mid - math.pi / 4, mid + math.pi / 4
        try:
            out[r - 1] = brentq(f, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=max_iter)
        except RuntimeError as exc:  # brentq raises RuntimeError on non-convergence
            raise ConvergenceError(
                f"free-free root {r} not found in [{lo:.6f}, {hi:.6f}] within {max_iter} "
                "Brent iterations"
            ) from exc
    return out


def eigenfrequencies_hz(beam: Beam, n_flexible: int, *, rigid: bool = True) -> NDArray[np.float64]:
    """Eigenfrequencies of the free-free beam in Hz (eq. (2.16)).

    ``f_r = (beta_r L)^2 / (2 pi L^2) * sqrt(EI / (rho A))``.

    Parameters
    ----------
    beam : Beam
    n_flexible : int
        Number of flexible modes.
    rigid : bool
        Prepend the two rigid-body modes (``0, 0``).

    Returns
    -------
    ndarray
        Ascending frequencies in Hz.
    """
    bl = free_free_roots(n_flexible)
    L = beam.length_m
    f = bl**2 / (2 * math.pi * L**2) * math.sqrt(beam.bending_stiffness_nm2 / beam.mass_per_length_kg_m)
    return np.concatenate([np.zeros(2), f]) if rigid else f


def mode_shapes(beam: Beam, x_m: ArrayLike, n_flexible: int, *, rigid: bool = True) -> NDArray[np.float64]:
    """Mass-normalized free-free mode shapes ``W_r(x)`` (solutions of eq. (2.16)).

    Flexible mode ``r`` is ``W = cos(bx) + cosh(bx) - s (sin(bx) + sinh(bx))`` with
    ``s = (cosh bL - cos bL) / (sinh bL - sin bL)``, evaluated in an overflow-free
    form (growing exponentials are scaled by ``exp(-bL)``), and scaled by
    ``1/sqrt(m L)`` (the unscaled shape has ``int W^2 dx = L``).  The rigid modes
    are ``1/sqrt(m L)`` (translation) and ``sqrt(12/(m L^3)) (x - L/2)`` (rotation).

    Parameters
    ----------
    beam : Beam
    x_m : array_like
        Positions in m, within ``[0, L]``.
    n_flexible : int
        Number of flexible modes.
    rigid : bool
        Include the two rigid-body modes first.

    Returns
    -------
    ndarray, shape (n_modes, n_x)
        Mode ``r`` at position ``x_m[j]`` in row ``r``, column ``j``, in units of
        ``1/sqrt(kg)``.

    Raises
    ------
    DataError
        If a position lies outside the beam.
    """
    x = np.atleast_1d(as_array(x_m, "x_m"))
    L = beam.length_m
    _check_on_beam(x, L, "x_m")
    m = beam.mass_per_length_kg_m
    rows = []
    if rigid:
        rows.append(np.full(x.shape, 1.0 / math.sqrt(m * L)))
        rows.append((x - L / 2) * math.sqrt(12.0 / (m * L**3)))
    for bl in free_free_roots(n_flexible):
        b = bl / L
        eb = math.exp(-bl)
        denom = 1.0 - eb * eb - 2.0 * math.sin(bl) * eb  # 2 sinh(bL) exp(-bL) - 2 sin(bL) exp(-bL)
        sigma = (1.0 + eb * eb - 2.0 * math.cos(bl) * eb) / denom  # (cosh - cos)/(sinh - sin)
        bx = b * x
        # cosh(bx) - sigma sinh(bx) = (1 - sigma)/2 e^{bx} + (1 + sigma)/2 e^{-bx}, with
        # (1 - sigma)/2 e^{bx} = (cos bL - sin bL - e^{-bL}) / denom * e^{b(x - L)}
        grow = (math.cos(bl) - math.sin(bl) - eb) / denom * np.exp(bx - bl)
        w = np.cos(bx) - sigma * np.sin(bx) + grow + 0.5 * (1.0 + sigma) * np.exp(-bx)
        rows.append(w / math.sqrt(m * L))
    return np.array(rows).reshape(len(rows), x.size)


def modal_frf(
    beam: Beam,
    x_sensor_m: float,
    x_actuator_m: float,
    omega_rad_s: ArrayLike,
    n_flexible: int,
    *,
    damping_ratio: float = 0.0,
) -> NDArray[np.complex128]:
    """Transfer function from a point force to a deflection as the modal sum (2.20).

    ``G(x_s, x_a, j w) = sum_r W_r(x_s) W_r(x_a) / (-w^2 + 2 zeta w_r j w + w_r^2)``,
    including the two rigid-body modes (double integrators).

    Parameters
    ----------
    beam : Beam
    x_sensor_m, x_actuator_m : float
        Sensor and actuator positions in m.
    omega_rad_s : array_like
        Frequencies in rad/s (must be > 0 because of the rigid-body modes).
    n_flexible : int
        Number of flexible modes kept in the (truncated) sum.
    damping_ratio : float
        Modal damping ratio ``zeta`` applied to every flexible mode.

    Returns
    -------
    ndarray, complex, shape (n_freq,)
        Compliance in m/N.
    """
    w = np.atleast_1d(as_array(omega_rad_s, "omega_rad_s"))
    if np.any(w <= 0):
        raise DataError("omega_rad_s must be > 0 (the free-free beam has rigid-body modes)")
    zeta = as_positive_float(damping_ratio, "damping_ratio", allow_zero=True)
    ws = 2 * math.pi * eigenfrequencies_hz(beam, n_flexible)
    shp = mode_shapes(beam, [x_sensor_m, x_actuator_m], n_flexible)
    res = shp[:, 0] * shp[:, 1]
    s = 1j * w[:, None]
    return np.sum(res / (s**2 + 2 * zeta * ws * s + ws**2), axis=1)


def _check_on_beam(x: NDArray[np.float64], L: float, name: str) -> None:
    tol = 1e-12 * L
    if np.any(x < -tol) or np.any(x > L + tol):
        bad = x[(x < -tol) | (x > L + tol)]
        raise DataError(
            f"{name} has position(s) {bad.tolist()} m outside the beam [0, {L}] m; "
            "positions are measured from the left end"
        )
