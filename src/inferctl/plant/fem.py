"""Finite-element model of the flexible beam (thesis Sec. 2.3, Fig. 2.5).

Euler-Bernoulli beam elements with cubic Hermite shape functions (nodal
deflection and slope), consistent mass, plus the attachments of the setup: point
masses (actuator coils, sensor targets), leaf springs to the ground (translational
and rotational stiffness at any position) and small spring-mass oscillators
attached to the beam (e.g. a loose bracket).  Positions need not lie on nodes:
point quantities are interpolated with the element shape functions, which is the
consistent (variationally exact) way for a cubic element.

The undamped generalized eigenproblem ``K phi = omega^2 M phi`` gives
mass-normalized mode shapes; with modal or Rayleigh damping the model is
diagonal in modal coordinates (the discrete counterpart of eq. (2.18)-(2.20)),
and :func:`modal_state_space` returns it as a python-control ``StateSpace`` in
modal form, one ``2x2`` block ``[[0, 1], [-omega_r^2, -c_r]]`` per mode with state
``(q_r, dq_r/dt)``, sorted by frequency.

:func:`engineer_model` is the first-principles model of the thesis (Fig. 2.4,
2.5): a coarse symmetric FEM of the 500 x 20 x 2 mm steel beam with the nominal
actuator and sensor layout and a handful of modes, from ``u = a1 = a3`` to
``[z = s2, y = (s1 + s3)/2]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh

from inferctl._checks import as_array, as_positive_float
from inferctl.errors import DataError, ShapeError
from inferctl.plant import params as nominal
from inferctl.plant.beam import Beam, BeamGeometry, Material

__all__ = [
    "FORCE_CONSTANT_N_A",
    "NOMINAL_ACTUATORS_M",
    "NOMINAL_MATERIAL",
    "NOMINAL_SENSORS_M",
    "EngineerModelOptions",
    "FemBeam",
    "GroundSpring",
    "ModalDamping",
    "ModalModel",
    "Oscillator",
    "PointMass",
    "RayleighDamping",
    "assemble",
    "engineer_model",
    "engineer_modes_hz",
    "modal_analysis",
    "modal_blocks",
    "modal_state_space",
    "nominal_masses",
    "nominal_springs",
]


@dataclass(frozen=True)
class PointMass:
    """A rigid point mass on the beam (actuator coil, sensor target).

    Parameters
    ----------
    x_m : float
        Position along the beam in m (from the left end).
    mass_kg : float
        Mass in kg.
    """

    x_m: float
    mass_kg: float


@dataclass(frozen=True)
class GroundSpring:
    """A spring from the beam to the ground (a leaf spring of the suspension).

    Parameters
    ----------
    x_m : float
        Position in m.
    k_trans_n_m : float
        Translational stiffness in N/m (acts on the deflection ``w(x)``).
    k_rot_nm_rad : float
        Rotational stiffness in N m/rad (acts on the slope ``w'(x)``).
    """

    x_m: float
    k_trans_n_m: float = 0.0
    k_rot_nm_rad: float = 0.0


@dataclass(frozen=True)
class Oscillator:
    """A secondary mass attached to the beam by a spring (e.g. a loose bracket).

    Adds one degree of freedom ``v`` (absolute deflection of the mass); the spring
    acts on the relative deflection ``v - w(x_m)``.

    Parameters
    ----------
    x_m : float
        Attachment point in m.
    mass_kg : float
        Secondary mass in kg.
    k_n_m : float
        Linear spring stiffness in N/m (the linearization of any nonlinear spring).
    """

    x_m: float
    mass_kg: float
    k_n_m: float


@dataclass(frozen=True)
class ModalDamping:
    """Modal damping: the same damping ratio ``zeta`` for every mode (``c_r = 2 zeta omega_r``)."""

    zeta: float = 0.01

    def coefficients(self, omega_rad_s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return ``c_r = 2 zeta omega_r`` (1/s) per mode."""
        return 2.0 * as_positive_float(self.zeta, "zeta", allow_zero=True) * omega_rad_s


@dataclass(frozen=True)
class RayleighDamping:
    """Rayleigh damping ``C = alpha M + beta K`` (diagonal in modal coordinates).

    In modal coordinates ``c_r = alpha + beta omega_r^2`` (so ``zeta_r = alpha/(2 omega_r)
    + beta omega_r / 2``).
    """

    alpha_1_s: float = 0.0
    beta_s: float = 0.0

    def coefficients(self, omega_rad_s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Return ``c_r = alpha + beta omega_r^2`` (1/s) per mode."""
        return self.alpha_1_s + self.beta_s * omega_rad_s**2


Damping = ModalDamping | RayleighDamping


@dataclass(frozen=True, eq=False)
class FemBeam:
    """Assembled finite-element matrices.

    Attributes
    ----------
    beam : Beam
    n_elements : int
    M, K : ndarray, shape (n_dof, n_dof)
        Mass and stiffness matrices.  DOFs ``2i, 2i+1`` are deflection and slope of
        node ``i``; each oscillator adds one DOF after the beam DOFs.
    oscillators : tuple of Oscillator
    """

    beam: Beam
    n_elements: int
    M: NDArray[np.float64]
    K: NDArray[np.float64]
    oscillators: tuple[Oscillator, ...] = ()

    @property
    def n_beam_dofs(self) -> int:
        """Number of beam DOFs (``2 (n_elements + 1)``)."""
        return 2 * (self.n_elements + 1)

    @property
    def n_dofs(self) -> int:
        """Total number of DOFs."""
        return int(self.M.shape[0])

    def displacement_row(self, x_m: float) -> NDArray[np.float64]:
        """Row vector ``N(x)`` with ``w(x) = N(x) @ dofs`` (Hermite interpolation)."""
        return _interp_row(self, x_m, derivative=False)

    def slope_row(self, x_m: float) -> NDArray[np.float64]:
        """Row vector ``N'(x)`` with ``w'(x) = N'(x) @ dofs``."""
        return _interp_row(self, x_m, derivative=True)

    def oscillator_relative_row(self, index: int) -> NDArray[np.float64]:
        """Row vector of the relative deflection ``v - w(x)`` of oscillator ``index``."""
        osc = self.oscillators[index]
        row = -self.displacement_row(osc.x_m)
        row[self.n_beam_dofs + index] += 1.0
        return row


def _check_position(x_m: float, L: float, what: str) -> float:
    try:
        x = float(x_m)
    except (TypeError, ValueError) as exc:
        raise DataError(f"{what} position must be a number, got {x_m!r}") from exc
    if not math.isfinite(x) or x < -1e-12 * L or x > L * (1 + 1e-12):
        raise DataError(
            f"{what} position {x_m!r} m lies outside the beam [0, {L}] m; positions are "
            "measured from the left end of the beam"
        )
    return min(max(x, 0.0), L)


def _interp_row(fem: FemBeam, x_m: float, *, derivative: bool) -> NDArray[np.float64]:
    L = fem.beam.length_m
    x = _check_position(x_m, L, "sensor/actuator/attachment")
    h = L / fem.n_elements
    e = min(int(x / h), fem.n_elements - 1)
    xi = (x - e * h) / h
    if derivative:
        n = np.array([(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2,
                      (6 * xi - 6 * xi**2) / h, -2 * xi + 3 * xi**2])
    else:
        n = np.array([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                      3 * xi**2 - 2 * xi**3, h * (-(xi**2) + xi**3)])
    row = np.zeros(fem.n_dofs)
    row[2 * e : 2 * e + 4] = n
    return row


def assemble(
    beam: Beam,
    n_elements: int,
    *,
    point_masses: Sequence[PointMass] = (),
    springs: Sequence[GroundSpring] = (),
    oscillators: Sequence[Oscillator] = (),
    added_mass_per_length_kg_m: float = 0.0,
) -> FemBeam:
    """Assemble mass and stiffness matrices of the beam with its attachments.

    Element matrices (length ``h``, Hermite cubic): stiffness
    ``EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], ...]`` and consistent mass
    ``m h / 420 [[156, 22h, 54, -13h], ...]`` (standard Euler-Bernoulli element,
    e.g. the FEM reference [6] of the thesis).  A point mass adds ``m N^T N``, a
    ground spring ``k N^T N + k_rot N'^T N'``, an oscillator a DOF coupled by
    ``k (v - N w)^2 / 2``.

    Parameters
    ----------
    beam : Beam
    n_elements : int
        Number of equal elements (>= 1).
    point_masses, springs, oscillators : sequences
        Attachments (see :class:`PointMass`, :class:`GroundSpring`, :class:`Oscillator`).
    added_mass_per_length_kg_m : float
        Non-structural mass spread uniformly along the beam (cables, adhesive,
        target coatings) in kg/m; adds to the consistent mass, not to ``EI``.

    Returns
    -------
    FemBeam

    Raises
    ------
    DataError
        Bad element count, negative masses/stiffnesses, or a position outside the beam.
    """
    if int(n_elements) != n_elements or n_elements < 1:
        raise DataError(f"n_elements must be a positive integer, got {n_elements!r}")
    ne = int(n_elements)
    L = beam.length_m
    h = L / ne
    EI = beam.bending_stiffness_nm2
    m = beam.mass_per_length_kg_m + as_positive_float(
        added_mass_per_length_kg_m, "added_mass_per_length_kg_m", allow_zero=True
    )
    ke = EI / h**3 * np.array(
        [[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
         [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
    )
    me = m * h / 420 * np.array(
        [[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
         [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]
    )
    nb = 2 * (ne + 1)
    oscs = tuple(oscillators)
    n = nb + len(oscs)
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    for e in range(ne):
        sl = slice(2 * e, 2 * e + 4)
        M[sl, sl] += me
        K[sl, sl] += ke
    fem = FemBeam(beam, ne, M, K, oscs)
    for pm in point_masses:
        as_positive_float(pm.mass_kg, "point mass", allow_zero=True)
        r = fem.displacement_row(pm.x_m)
        M += pm.mass_kg * np.outer(r, r)
    for sp in springs:
        as_positive_float(sp.k_trans_n_m, "k_trans_n_m", allow_zero=True)
        as_positive_float(sp.k_rot_nm_rad, "k_rot_nm_rad", allow_zero=True)
        r = fem.displacement_row(sp.x_m)
        d = fem.slope_row(sp.x_m)
        K += sp.k_trans_n_m * np.outer(r, r) + sp.k_rot_nm_rad * np.outer(d, d)
    for i, osc in enumerate(oscs):
        as_positive_float(osc.mass_kg, "oscillator mass")
        as_positive_float(osc.k_n_m, "oscillator stiffness")
        M[nb + i, nb + i] += osc.mass_kg
        r = fem.oscillator_relative_row(i)
        K += osc.k_n_m * np.outer(r, r)
    return fem


@dataclass(frozen=True, eq=False)
class ModalModel:
    """Undamped modes of a FEM: ``K Phi = M Phi diag(omega^2)``, ``Phi^T M Phi = I``.

    Attributes
    ----------
    fem : FemBeam
    omega_rad_s : ndarray, shape (n_modes,)
        Eigenfrequencies in rad/s, ascending (tiny negative round-off clipped to 0).
    phi : ndarray, shape (n_dofs, n_modes)
        Mass-normalized mode shapes (columns), sign fixed so that the largest
        beam-deflection entry is positive.
    """

    fem: FemBeam
    omega_rad_s: NDArray[np.float64]
    phi: NDArray[np.float64]

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Eigenfrequencies in Hz."""
        return self.omega_rad_s / (2 * math.pi)

    @property
    def n_modes(self) -> int:
        """Number of modes kept."""
        return int(self.omega_rad_s.size)

    def shapes_at(self, x_m: ArrayLike) -> NDArray[np.float64]:
        """Mode-shape values ``W_r(x)`` at positions, shape (n_modes, n_x), in 1/sqrt(kg)."""
        x = np.atleast_1d(as_array(x_m, "x_m", ndim=None))
        rows = np.array([self.fem.displacement_row(float(xi)) for xi in x.ravel()])
        return (rows @ self.phi).T


def modal_analysis(
    fem: FemBeam, *, n_modes: int | None = None, f_max_hz: float | None = None
) -> ModalModel:
    """Solve the undamped eigenproblem and keep the lowest modes.

    Parameters
    ----------
    fem : FemBeam
    n_modes : int, optional
        Keep at most this many modes (lowest first).
    f_max_hz : float, optional
        Keep only modes at or below this frequency in Hz.

    Returns
    -------
    ModalModel
    """
    w2, phi = eigh(fem.K, fem.M)
    w = np.sqrt(np.clip(w2, 0.0, None))
    # round-off of the rigid-body modes of a free beam: treat |omega| < 1e-6 * scale as 0
    scale = max(float(w[-1]), 1.0)
    w[w < 1e-7 * scale] = 0.0
    keep = np.ones(w.size, dtype=bool)
    if f_max_hz is not None:
        keep &= w <= 2 * math.pi * float(f_max_hz)
    idx = np.flatnonzero(keep)
    if n_modes is not None:
        idx = idx[: int(n_modes)]
    w, phi = w[idx], phi[:, idx]
    beam_rows = phi[0 : fem.n_beam_dofs : 2]
    k = np.argmax(np.abs(beam_rows), axis=0)
    sign = np.sign(beam_rows[k, np.arange(phi.shape[1])])
    sign[sign == 0] = 1.0
    return ModalModel(fem, w, phi * sign)


def modal_state_space(
    modal: ModalModel,
    b_dof: ArrayLike,
    c_dof: ArrayLike,
    *,
    damping: Damping = ModalDamping(0.01),
    inputs: Sequence[str] = (),
    outputs: Sequence[str] = (),
) -> control.StateSpace:
    """Continuous-time modal state-space model (modal form of eq. (2.18)-(2.20)).

    Parameters
    ----------
    modal : ModalModel
    b_dof : array_like, shape (n_dofs, n_in)
        Generalized force per unit input (e.g. ``gain * N(x_a)^T``).
    c_dof : array_like, shape (n_out, n_dofs)
        Output rows (e.g. ``gain * N(x_s)``).
    damping : ModalDamping or RayleighDamping
    inputs, outputs : sequences of str
        Signal names.

    Returns
    -------
    control.StateSpace
        States ``(q_1, dq_1/dt, q_2, dq_2/dt, ...)`` sorted by frequency; no feedthrough.
    """
    n_dof = modal.fem.n_dofs
    b = as_array(b_dof, "b_dof")
    c = as_array(c_dof, "c_dof")
    if b.ndim == 1:
        b = b[:, None]
    if c.ndim == 1:
        c = c[None, :]
    if b.shape[0] != n_dof or c.ndim != 2 or c.shape[1] != n_dof:
        raise ShapeError(
            f"b_dof must be ({n_dof}, n_in) and c_dof (n_out, {n_dof}); got {b.shape}, {c.shape}"
        )
    A, B, C = modal_blocks(modal, b, c, damping)
    D = np.zeros((C.shape[0], B.shape[1]))
    kw: dict[str, object] = {}
    if inputs:
        kw["inputs"] = list(inputs)
    if outputs:
        kw["outputs"] = list(outputs)
    return control.ss(A, B, C, D, **kw)


def modal_blocks(
    modal: ModalModel,
    b_dof: NDArray[np.float64],
    c_dof: NDArray[np.float64],
    damping: Damping,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Return dense ``(A, B, C)`` of the modal model (block-diagonal ``A``)."""
    w = modal.omega_rad_s
    cdamp = damping.coefficients(w)
    nm = w.size
    A = np.zeros((2 * nm, 2 * nm))
    A[0::2, 1::2] = np.eye(nm)
    A[1::2, 0::2] = -np.diag(w**2)
    A[1::2, 1::2] = -np.diag(cdamp)
    B = np.zeros((2 * nm, b_dof.shape[1]))
    B[1::2] = modal.phi.T @ b_dof
    C = np.zeros((c_dof.shape[0], 2 * nm))
    C[:, 0::2] = c_dof @ modal.phi
    return A, B, C


# ------------------------------------------------------------------ engineer's model
NOMINAL_ACTUATORS_M = (0.050, 0.250, 0.450)
"""Actuator positions a1, a2, a3 in m (thesis Fig. 2.4)."""
NOMINAL_SENSORS_M = (0.050, 0.250, 0.450)
"""Sensor positions s1, s2, s3 in m (thesis Fig. 2.4)."""
FORCE_CONSTANT_N_A = 0.05
"""Actuator force constant in N/A used for ``u`` in A (chosen so that ``|Gy(1 Hz)|`` is
a few 1e-4 m/A with the suspension of :func:`engineer_model`; the thesis gives no value)."""


def nominal_masses() -> tuple[PointMass, ...]:
    """Nominal point masses: actuator/sensor masses and leaf-spring clamps (:mod:`.params`)."""
    return (
        PointMass(NOMINAL_ACTUATORS_M[0], nominal.MASS_OUTER_KG),
        PointMass(NOMINAL_ACTUATORS_M[1], nominal.MASS_MIDDLE_KG),
        PointMass(NOMINAL_ACTUATORS_M[2], nominal.MASS_OUTER_KG),
        PointMass(nominal.SPRING_POSITIONS_M[0], nominal.MASS_CLAMP_KG),
        PointMass(nominal.SPRING_POSITIONS_M[1], nominal.MASS_CLAMP_KG),
    )


def nominal_springs() -> tuple[GroundSpring, ...]:
    """Nominal leaf-spring suspension (:mod:`inferctl.plant.params`)."""
    return tuple(
        GroundSpring(x, nominal.SPRING_K_TRANS_N_M, nominal.SPRING_K_ROT_NM_RAD)
        for x in nominal.SPRING_POSITIONS_M
    )




NOMINAL_MATERIAL = Material(nominal.YOUNGS_MODULUS_PA, nominal.DENSITY_KG_M3)
"""Steel with the fitted effective Young's modulus."""


@dataclass(frozen=True)
class EngineerModelOptions:
    """Options of :func:`engineer_model` (defaults: the nominal setup of Sec. 2.1/2.3).

    Parameters
    ----------
    geometry, material : BeamGeometry, Material
        Steel beam 500 x 20 x 2 mm, rho = 7850 kg/m^3, effective E = 194.8 GPa.
    added_mass_per_length_kg_m : float
        Nominal non-structural mass (kg/m).
    n_elements : int
        FEM elements (coarse: 12).
    n_modes : int
        Modes kept, lowest first (7: up to mode 7 at about 430 Hz).
    point_masses : tuple of PointMass
        Nominal actuator/sensor masses (same defaults as the twin).
    springs : tuple of GroundSpring
        Nominal leaf-spring suspension (same defaults as the twin).
    damping : ModalDamping or RayleighDamping
        1 % modal damping.
    force_constant_n_a : float
        N/A per actuator.
    drop_hidden : bool
        Drop modes that the symmetric ``u -> [z, y]`` channel cannot see (the
        rotational modes, whose residues vanish by symmetry, Sec. 2.3); keeps the
        model minimal for synthesis.
    """

    geometry: BeamGeometry = field(default_factory=BeamGeometry)
    material: Material = NOMINAL_MATERIAL
    n_elements: int = 12
    n_modes: int = 7
    added_mass_per_length_kg_m: float = nominal.ADDED_MASS_PER_LENGTH_KG_M
    point_masses: tuple[PointMass, ...] = field(default_factory=nominal_masses)
    springs: tuple[GroundSpring, ...] = field(default_factory=nominal_springs)
    damping: Damping = ModalDamping(0.01)
    force_constant_n_a: float = FORCE_CONSTANT_N_A
    drop_hidden: bool = True


def engineer_model(options: EngineerModelOptions | None = None) -> control.StateSpace:
    """Build the engineer's first-principles model ``u -> [z, y]`` (thesis Sec. 2.3, Fig. 2.5).

    A coarse, perfectly symmetric FEM: no actuator/sensor mismatch, no delay, no
    sampling, no nonlinearity, only the lowest modes.  Input ``u`` is the current in
    A applied to both a1 and a3 (``u = a1 = a3``); outputs ``z = s2`` and
    ``y = (s1 + s3)/2`` in m.

    Parameters
    ----------
    options : EngineerModelOptions, optional

    Returns
    -------
    control.StateSpace
        Continuous-time, modal form sorted by frequency, inputs ``("u",)``, outputs
        ``("z", "y")``.
    """
    o = options or EngineerModelOptions()
    beam = Beam(o.geometry, o.material)
    fem = assemble(beam, o.n_elements, point_masses=o.point_masses, springs=o.springs,
                   added_mass_per_length_kg_m=o.added_mass_per_length_kg_m)
    modal = modal_analysis(fem, n_modes=o.n_modes)
    a1, _, a3 = NOMINAL_ACTUATORS_M
    s1, s2, s3 = NOMINAL_SENSORS_M
    kf = as_positive_float(o.force_constant_n_a, "force_constant_n_a")
    b = kf * (fem.displacement_row(a1) + fem.displacement_row(a3))[:, None]
    c = np.vstack([fem.displacement_row(s2), 0.5 * (fem.displacement_row(s1) + fem.displacement_row(s3))])
    if o.drop_hidden:
        bm = modal.phi.T @ b[:, 0]
        cm = c @ modal.phi
        res = np.abs(bm) * np.max(np.abs(cm), axis=0)
        keep = res > 1e-9 * res.max()
        modal = ModalModel(fem, modal.omega_rad_s[keep], modal.phi[:, keep])
    return modal_state_space(modal, b, c, damping=o.damping, inputs=("u",), outputs=("z", "y"))


def engineer_modes_hz(options: EngineerModelOptions | None = None) -> NDArray[np.float64]:
    """Eigenfrequencies in Hz of the engineer's model, all modes (hidden ones included)."""
    o = options or EngineerModelOptions()
    fem = assemble(Beam(o.geometry, o.material), o.n_elements, point_masses=o.point_masses,
                   springs=o.springs, added_mass_per_length_kg_m=o.added_mass_per_length_kg_m)
    return modal_analysis(fem, n_modes=o.n_modes).freqs_hz
