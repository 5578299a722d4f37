"""Digital twin of the flexible-beam setup (thesis Ch. 2; SPEC stage 1).

The twin stands in for the physical setup of Sec. 2.1: a fine finite-element beam
(:mod:`inferctl.plant.fem`) with point masses, leaf-spring suspension, modal
damping, a loose bracket (secondary mass on a hardening spring, the "nonlinear
phenomenon near 130 Hz" of Sec. 2.3), slightly mismatched actuators and sensors
(so the rotational modes near 100 and 330 Hz show weakly, as in Fig. 2.3), modes far
above the Nyquist frequency (aliasing, Sec. 2.3), a zero-order hold at 1 kHz, a
one-sample computational delay, sensor noise and 0.25 um quantization.

Signals (see docs/CONVENTIONS.md): digital plant input ``u`` in A drives a1 and a3
(``u = a1 = a3``); outputs ``z = s2`` and ``y = (s1 + s3)/2`` in m, order
``("z", "y")``.  At sample ``k`` the sensors are sampled, the controller computes
``u_c[k]`` from ``[r_z[k], e_y[k]]`` with ``e_y = r_y - y_meas``, the plant input
``u[k] = u_c[k] + r_u[k]`` is recorded, and it reaches the actuators ``delay``
samples later through the ZOH.  :meth:`DigitalTwin.frf` and
:meth:`DigitalTwin.linear_model` are exactly this linear chain (nonlinearity
linearized at rest, noise off).

Signal-to-noise ratio.  The SNR is defined in the time domain as
``20 log10(rms(y_0) / rms(y - y_0))`` with ``y_0`` the noise-free output
(:meth:`ClosedLoopRecord.snr_y_db`).  The default noise level gives about 50 dB
(Sec. 2.1) for the reference identification experiment
:data:`REFERENCE_EXCITATION` (closed loop with the experimental controller of
eq. (4.19), multisine ``r_u`` of 1..499 Hz, 1 s period, RMS 1.25 A).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import control
import numpy as np
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array, as_positive_float
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.plant import _kernel
from inferctl.plant import params as nominal
from inferctl.plant.beam import Beam, BeamGeometry, Material
from inferctl.plant.fem import (
    NOMINAL_ACTUATORS_M,
    NOMINAL_SENSORS_M,
    GroundSpring,
    ModalModel,
    Oscillator,
    PointMass,
    assemble,
    modal_analysis,
)

if TYPE_CHECKING:
    from inferctl.plant.channels import Channels
    from inferctl.plant.twin_channels import ChannelTwin

__all__ = ["REFERENCE_EXCITATION", "ClosedLoopRecord", "DigitalTwin", "TwinParams"]

REFERENCE_EXCITATION = {"rms_a": 1.25, "f_min_hz": 1.0, "f_max_hz": 499.0, "period_s": 1.0}
"""Identification excitation for which the default noise gives ~50 dB output SNR."""


@dataclass(frozen=True)
class TwinParams:
    """All parameters of the digital twin, with the reason for each default.

    Structure (thesis Sec. 2.1; fitted values from :mod:`inferctl.plant.params`):

    Parameters
    ----------
    geometry : BeamGeometry
        500 x 20 x 2 mm (Sec. 2.1).
    material : Material
        Steel, rho = 7850 kg/m^3, effective E = 194.8 GPa (fitted to the measured modes).
    added_mass_per_length_kg_m : float
        0.0126 kg/m non-structural mass (cables, adhesive); fitted.
    n_elements : int
        50 Hermite elements: the first 20 flexible modes converge to < 1e-4.
    f_max_hz : float
        Keep modes up to 5 kHz, far above the 500 Hz Nyquist frequency, so that
        aliasing appears in sampled data (Sec. 2.3: "resonances beyond Nyquist").
    mass_outer_kg, mass_middle_kg : float
        Moving masses (coil + target) at 50/450 mm and at 250 mm; fitted.
    mass_clamp_kg : float
        Mass of each leaf-spring clamp, at the spring positions; fitted (it keeps
        the node of mode 5 away from the actuators, so 185 Hz shows in ``Gy``).
    spring_positions_m, spring_k_trans_n_m, spring_k_rot_nm_rad : float
        Two leaf springs near the ends giving the suspension modes 4.5 Hz
        (translation) and 10 Hz (rotation) of Fig. 2.3.
    zeta_suspension : float
        2 % damping of the two suspension modes (leaf springs are lossy).
    zeta_flexible : float
        0.8 % damping of the flexible modes (sharp resonances of Fig. 2.3).
    zeta_flexible_modes : tuple of float
        Damping of the flexible beam modes one by one, in ascending frequency (the
        suspension and bracket modes excluded); modes past the end of the tuple keep
        ``zeta_flexible``.  Empty by default (every flexible mode at ``zeta_flexible``).
    force_constant_n_a : float
        0.05 N/A per actuator, so ``|Gy(1 Hz)|`` is about 4e-4 m/A.
    actuator_positions_m : tuple of float
        a1, a2, a3 at 50, 250, 450 mm (Fig. 2.4).
    actuator_gains : tuple of float
        Relative gains of a1, a2, a3 (1.03, 1.00, 0.97): a few percent coil/magnet
        spread, so ``u = a1 = a3`` excites the rotational modes weakly.
    sensor_positions_m : tuple of float
        s1, s2, s3 mounted about 1 mm off nominal (50.8, 251.0, 449.3 mm) so s2 is
        not exactly in the node of the rotational modes.
    sensor_gains : tuple of float
        Relative gains of s1, s2, s3 (1.01, 0.995, 0.99): 1 % calibration spread.
    sensor_offsets_m : tuple of float
        Constant offsets of s1, s2, s3 in m added to the measurements (before the
        quantizer, like the noise); zero by default (the thesis removes offsets).
    bracket_x_m, bracket_mass_kg, bracket_freq_hz, bracket_zeta : float
        Loose bracket at 150 mm: 2 g on a spring tuned to 130 Hz (clamped on
        the beam), 2 % damping: a weak extra resonance near 130 Hz (Sec. 2.3).
    bracket_k3_n_m3 : float
        Hardening cubic stiffness of the bracket spring in N/m^3 (force
        ``-k3 d^3`` on the relative deflection ``d``).  The default, 3e12 N/m^3,
        stiffens the 1.33 kN/m spring by about 1 % at 2 um relative deflection,
        the RMS bracket motion under :data:`REFERENCE_EXCITATION`.  Measured on a
        noise-free 30 s closed-loop multisine run with ``K_exp``: the FRF of the
        best linear approximation deviates from the small-signal truth by 0.04 %
        (median over 1-400 Hz) and by up to 3 % between 150 and 185 Hz, where the
        bracket couples to mode 5 (3e13 gave 53 % at 185 Hz: not weak).  0 disables it.
    bracket_k3_cap : float
        The added secant stiffness ``k3 d^2`` saturates smoothly at this multiple
        of the linear bracket stiffness (force ``-k3 d^3 / (1 + k3 d^2 / (cap k_b))``),
        like a loose part that bottoms out; 1.0 (the bracket frequency rises by at
        most 41 %).  This keeps the sub-stepped simulation stable at any amplitude.
    n_substeps : int
        Sub-steps per sample for the nonlinear spring (4: 30 sub-steps per period
        of the 130 Hz bracket; the linear part is exact regardless).
    nl_modes_max_hz : float
        The nonlinear bracket force is projected on the modes up to 700 Hz
        (the bracket mode and its neighbours); the kilohertz modes, which a
        sub-step of 0.25 ms cannot resolve, stay exactly linear.  Without this
        projection the explicit force hold would destabilize them.
    ts_s : float
        Sampling time 1 ms (1 kHz, Sec. 2.1).
    delay_samples : int
        One-sample computational delay of the real-time target (RTAI).
    quantization_m : float
        Sensor resolution 0.25 um (Sec. 2.1); 0 disables.
    noise_std_m : float
        White sensor noise per sensor in m, added before the quantizer: 0.12 um, about
        half a quantization step, so that it dithers the 0.25 um quantizer.  With less
        (0.05 um was tried) the quantization error of a periodic signal is itself periodic,
        does not average out over periods and biases the FRF far beyond its estimated
        variance (measured on a 200 s run: median |error|/std 2.65 against 0.89 at
        0.12 um).  With the quantization and drift it gives an output SNR of 49 dB (y) and
        47 dB (z) under :data:`REFERENCE_EXCITATION` (thesis: about 50 dB).
    drift_std_m, drift_corner_hz : float
        Slowly coloured sensor noise (first-order low-pass, thermal drift of the
        fibre-optic sensors) with the given standard deviation and corner.
    """

    geometry: BeamGeometry = field(default_factory=BeamGeometry)
    material: Material = field(
        default_factory=lambda: Material(nominal.YOUNGS_MODULUS_PA, nominal.DENSITY_KG_M3)
    )
    added_mass_per_length_kg_m: float = nominal.ADDED_MASS_PER_LENGTH_KG_M
    n_elements: int = 50
    f_max_hz: float = 5000.0
    mass_outer_kg: float = nominal.MASS_OUTER_KG
    mass_middle_kg: float = nominal.MASS_MIDDLE_KG
    mass_clamp_kg: float = nominal.MASS_CLAMP_KG
    spring_positions_m: tuple[float, float] = nominal.SPRING_POSITIONS_M
    spring_k_trans_n_m: float = nominal.SPRING_K_TRANS_N_M
    spring_k_rot_nm_rad: float = nominal.SPRING_K_ROT_NM_RAD
    zeta_suspension: float = 0.02
    zeta_flexible: float = 0.008
    zeta_flexible_modes: tuple[float, ...] = ()
    force_constant_n_a: float = 0.05
    actuator_positions_m: tuple[float, float, float] = NOMINAL_ACTUATORS_M
    actuator_gains: tuple[float, float, float] = (1.03, 1.00, 0.97)
    sensor_positions_m: tuple[float, float, float] = (0.0508, 0.2510, 0.4493)
    sensor_gains: tuple[float, float, float] = (1.01, 0.995, 0.99)
    sensor_offsets_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bracket_x_m: float = 0.150
    bracket_mass_kg: float = 0.002
    bracket_freq_hz: float = 130.0
    bracket_zeta: float = 0.02
    bracket_k3_n_m3: float = 3.0e12
    bracket_k3_cap: float = 1.0
    n_substeps: int = 4
    nl_modes_max_hz: float = 700.0
    ts_s: float = 1e-3
    delay_samples: int = 1
    quantization_m: float = 0.25e-6
    noise_std_m: float = 0.12e-6
    drift_std_m: float = 0.03e-6
    drift_corner_hz: float = 0.5

    def linear(self) -> TwinParams:
        """Return a copy without nonlinearity, noise and quantization (for exactness tests)."""
        return replace(self, bracket_k3_n_m3=0.0, quantization_m=0.0, noise_std_m=0.0,
                       drift_std_m=0.0)

    def symmetric(self) -> TwinParams:
        """Return a copy without actuator/sensor mismatch (rotational modes hidden)."""
        return replace(self, actuator_gains=(1.0, 1.0, 1.0), sensor_gains=(1.0, 1.0, 1.0),
                       sensor_positions_m=NOMINAL_SENSORS_M,
                       actuator_positions_m=NOMINAL_ACTUATORS_M)


@dataclass(frozen=True, eq=False)
class ClosedLoopRecord:
    """Samples of one closed-loop run of the twin.

    Attributes
    ----------
    ts_s : float
        Sampling time in s.
    r_z, r_y, r_u : ndarray, shape (n,)
        References and input disturbance as given.
    u : ndarray, shape (n,)
        Digital plant input ``u = u_c + r_u`` in A.
    y, z : ndarray, shape (n,)
        Measured outputs ``(s1 + s3)/2`` and ``s2`` in m (noise and quantization included).
    sensors : ndarray, shape (n, 3)
        Measured s1, s2, s3 in m.
    seed : int
        Seed of the noise generator.
    noise_free_y, noise_free_z : ndarray or None
        Outputs without sensor noise/quantization (same run, same input).
    """

    ts_s: float
    r_z: NDArray[np.float64]
    r_y: NDArray[np.float64]
    r_u: NDArray[np.float64]
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    z: NDArray[np.float64]
    sensors: NDArray[np.float64]
    seed: int
    noise_free_y: NDArray[np.float64] | None = None
    noise_free_z: NDArray[np.float64] | None = None

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.u.size)

    @property
    def t_s(self) -> NDArray[np.float64]:
        """Sample times in s."""
        return np.asarray(np.arange(self.n_samples) * self.ts_s, dtype=float)

    def snr_y_db(self, *, skip: int = 0) -> float:
        """Output SNR ``20 log10(rms(y_0) / rms(y - y_0))`` in dB (samples from ``skip``)."""
        if self.noise_free_y is None:
            raise DataError("this record has no noise-free output; SNR cannot be computed")
        y0 = self.noise_free_y[skip:]
        n = self.y[skip:] - y0
        y0 = y0 - y0.mean()
        return float(20 * np.log10(np.sqrt(np.mean(y0**2)) / np.sqrt(np.mean(n**2))))


def _expm_zoh(a: NDArray[np.float64], b: NDArray[np.float64], h: float) -> tuple[NDArray, NDArray]:
    """Exact ZOH discretization of a batch of modal blocks ``a`` (n,2,2), ``b`` (n,2,m)."""
    n, _, m = b.shape
    big = np.zeros((n, 2 + m, 2 + m))
    big[:, :2, :2] = a * h
    big[:, :2, 2:] = b * h
    e = scipy.linalg.expm(big)
    return e[:, :2, :2].copy(), e[:, :2, 2:].copy()


@dataclass(frozen=True, eq=False)
class DigitalTwin:
    """The digital twin of the flexible-beam setup; build it with :meth:`build`.

    Attributes
    ----------
    params : TwinParams
    modal : ModalModel
        Undamped modes of the linear structure (beam + bracket, linear spring).
    kinds : tuple of str
        ``"translation"``, ``"rotation"`` or ``"bracket"`` per mode.
    """

    params: TwinParams
    modal: ModalModel
    kinds: tuple[str, ...]
    damping_1_s: NDArray[np.float64]
    b_act: NDArray[np.float64]
    c_sens: NDArray[np.float64]
    b_nl: NDArray[np.float64]
    c_nl: NDArray[np.float64]
    Ad: NDArray[np.float64]
    Bd: NDArray[np.float64]
    Ad_sub: NDArray[np.float64]
    Bd_sub: NDArray[np.float64]

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, params: TwinParams | None = None) -> DigitalTwin:
        """Assemble the FEM, compute the modes and discretize them exactly (ZOH).

        Parameters
        ----------
        params : TwinParams, optional
            Default :class:`TwinParams` ().

        Returns
        -------
        DigitalTwin
            The twin, ready to run closed-loop experiments.

        Examples
        --------
        >>> twin = DigitalTwin.build()
        >>> twin.fs_hz, [round(float(f), 1) for f in twin.modes_hz()[:3]]   # thesis Fig. 2.3: 4-5, 10, 35 Hz
        (1000.0, [4.5, 10.0, 34.7])
        """
        p = params if params is not None else TwinParams()
        ts = as_positive_float(p.ts_s, "ts_s")
        if int(p.delay_samples) != p.delay_samples or p.delay_samples < 0:
            raise DataError(f"delay_samples must be a non-negative integer, got {p.delay_samples!r}")
        if int(p.n_substeps) != p.n_substeps or p.n_substeps < 1:
            raise DataError(f"n_substeps must be a positive integer, got {p.n_substeps!r}")
        beam = Beam(p.geometry, p.material)
        L = beam.length_m
        masses = (
            PointMass(p.actuator_positions_m[0], p.mass_outer_kg),
            PointMass(p.actuator_positions_m[1], p.mass_middle_kg),
            PointMass(p.actuator_positions_m[2], p.mass_outer_kg),
            *(PointMass(x, p.mass_clamp_kg) for x in p.spring_positions_m),
        )
        springs = tuple(
            GroundSpring(x, p.spring_k_trans_n_m, p.spring_k_rot_nm_rad) for x in p.spring_positions_m
        )
        kb = p.bracket_mass_kg * (2 * math.pi * p.bracket_freq_hz) ** 2
        oscs = (Oscillator(p.bracket_x_m, p.bracket_mass_kg, kb),) if p.bracket_mass_kg > 0 else ()
        fem = assemble(beam, p.n_elements, point_masses=masses, springs=springs, oscillators=oscs,
                       added_mass_per_length_kg_m=p.added_mass_per_length_kg_m)
        modal = modal_analysis(fem, f_max_hz=p.f_max_hz)
        phi = modal.phi
        # mode kinds: bracket (energy in the bracket DOF), translation/rotation (symmetry)
        x_chk = np.linspace(0.0, L, 41)
        w_chk = modal.shapes_at(x_chk)
        sym = np.sum(w_chk * w_chk[:, ::-1], axis=1) / np.sum(w_chk**2, axis=1)
        kinds = []
        for r in range(modal.n_modes):
            if oscs and p.bracket_mass_kg * phi[fem.n_beam_dofs, r] ** 2 > 0.5:
                kinds.append("bracket")
            else:
                kinds.append("translation" if sym[r] > 0 else "rotation")
        zeta = np.full(modal.n_modes, float(p.zeta_flexible))
        zeta[:2] = p.zeta_suspension
        zeta[[k == "bracket" for k in kinds]] = p.bracket_zeta
        flex = [r for r in range(2, modal.n_modes) if kinds[r] != "bracket"]
        for r, z_r in zip(flex, p.zeta_flexible_modes, strict=False):
            zeta[r] = z_r
        cdamp = 2 * zeta * modal.omega_rad_s
        # transducers (modal): actuator forces per A, sensor displacements
        b_act = np.column_stack([
            p.force_constant_n_a * g * (phi.T @ fem.displacement_row(x))
            for g, x in zip(p.actuator_gains, p.actuator_positions_m, strict=True)
        ])
        for x in p.sensor_positions_m:
            fem.displacement_row(x)  # raises DataError for a sensor outside the beam
        c_sens = np.vstack([
            g * (fem.displacement_row(x) @ phi)
            for g, x in zip(p.sensor_gains, p.sensor_positions_m, strict=True)
        ])
        rel = fem.oscillator_relative_row(0) @ phi if oscs else np.zeros(modal.n_modes)
        # continuous modal blocks, inputs [a1, a2, a3, f_nl]
        nm = modal.n_modes
        a = np.zeros((nm, 2, 2))
        a[:, 0, 1] = 1.0
        a[:, 1, 0] = -modal.omega_rad_s**2
        a[:, 1, 1] = -cdamp
        b = np.zeros((nm, 2, 4))
        b[:, 1, :3] = b_act
        b[:, 1, 3] = rel
        Ad, Bd = _expm_zoh(a, b, ts)
        Ad_s, Bd_s = _expm_zoh(a, b, ts / p.n_substeps)
        return cls(p, modal, tuple(kinds), cdamp, b_act, c_sens, rel, rel, Ad, Bd, Ad_s, Bd_s)

    # ------------------------------------------------------------------ properties
    @property
    def bracket_k_n_m(self) -> float:
        """Linear stiffness of the bracket spring in N/m (``m_b (2 pi f_b)^2``)."""
        p = self.params
        return float(p.bracket_mass_kg * (2 * math.pi * p.bracket_freq_hz) ** 2)

    @property
    def ts_s(self) -> float:
        """Sampling time in s."""
        return float(self.params.ts_s)

    @property
    def fs_hz(self) -> float:
        """Sampling frequency in Hz."""
        return 1.0 / self.ts_s

    @property
    def timebase(self) -> Discrete:
        """Discrete time base of the sampled data."""
        return Discrete(self.ts_s)

    @property
    def truth(self) -> DigitalTwin:
        """The twin's truth capability (:class:`~inferctl.experiment.truth.Truth`): itself."""
        return self

    def with_channels(self, channels: Channels | str) -> ChannelTwin:
        """Return the twin with a selection of inputs, measured outputs and performance variables.

        Parameters
        ----------
        channels : Channels or str
            A :class:`~inferctl.plant.channels.Channels` or a preset name (``"siso"``,
            ``"a1_a3"``, ``"over_actuated"``).

        Returns
        -------
        ChannelTwin
            Exact FRF, linear model, linear closed loop and closed-loop runs for ``m`` inputs
            and ``p`` outputs (:mod:`inferctl.plant.twin_channels`).
        """
        from inferctl.plant.channels import Channels as _Channels  # noqa: PLC0415 (cycle)
        from inferctl.plant.twin_channels import ChannelTwin as _ChannelTwin  # noqa: PLC0415

        ch = _Channels.preset(channels) if isinstance(channels, str) else channels
        return _ChannelTwin(self, ch)

    def modes_hz(self) -> NDArray[np.float64]:
        """Undamped eigenfrequencies in Hz, ascending, of the linear structure.

        Includes the two suspension modes (first), all flexible beam modes up to
        ``params.f_max_hz`` and the bracket mode near 130 Hz (see :attr:`kinds`).
        """
        return self.modal.freqs_hz.copy()

    def beam_modes_hz(self) -> NDArray[np.float64]:
        """Eigenfrequencies in Hz without the bracket mode."""
        return self.modal.freqs_hz[[k != "bracket" for k in self.kinds]]

    def mode_shapes(self, x_m: ArrayLike) -> NDArray[np.float64]:
        """Mass-normalized beam deflection of every mode at ``x_m``, shape (n_modes, n_x)."""
        return self.modal.shapes_at(x_m)

    # ------------------------------------------------------------------ linear responses
    def _modal_frf(self, omega_rad_s: ArrayLike, b: NDArray, c: NDArray) -> NDArray[np.complex128]:
        w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
        if np.any(w < 0) or (w.size and w.max() > math.pi / self.ts_s * (1 + 1e-12)):
            raise DataError(
                f"omega_rad_s must lie in [0, pi/ts_s] = [0, {math.pi / self.ts_s:.6g}] rad/s "
                f"(Nyquist {0.5 / self.ts_s:g} Hz); got {w.min():.6g}..{w.max():.6g} rad/s"
            )
        z = np.exp(1j * w * self.ts_s)
        A = self.Ad
        # (zI - A)^{-1} for 2x2 blocks, frequency x mode
        a00 = z[:, None] - A[None, :, 0, 0]
        a11 = z[:, None] - A[None, :, 1, 1]
        a01 = -A[None, :, 0, 1]
        a10 = -A[None, :, 1, 0]
        det = a00 * a11 - a01 * a10
        # only q (row 0 of the inverse) is observed: row0 = [a11, -a01] / det
        g0 = a11 / det
        g1 = -a01 / det
        resp = g0[:, :, None] * b[None, :, 0, :] + g1[:, :, None] * b[None, :, 1, :]  # (f, m, in)
        out = np.einsum("om,fmi->foi", c, resp)
        return out * (z ** (-int(self.params.delay_samples)))[:, None, None]

    def _u_columns(self) -> NDArray[np.float64]:
        return (self.Bd[:, :, 0] + self.Bd[:, :, 2])[:, :, None]

    def _zy_rows(self) -> NDArray[np.float64]:
        c = self.c_sens
        return np.vstack([c[1], 0.5 * (c[0] + c[2])])

    def frf(self, omega_rad_s: ArrayLike) -> FrequencyResponse:
        """Exact linear FRF from the digital input ``u[k]`` to the sampled ``("z", "y")``.

        Includes the ZOH (exact discretization), the computational delay, the
        actuator/sensor mismatch, the modes above Nyquist (aliased) and the
        linearized bracket; no noise.  Time base ``Discrete(ts_s)``.

        Parameters
        ----------
        omega_rad_s : array_like, shape (n_freq,)
            Frequencies in rad/s in ``[0, pi/ts_s]``, strictly increasing.

        Returns
        -------
        FrequencyResponse
            Shape (n_freq, 2, 1), outputs ``("z", "y")``, input ``("u",)``, in m/A.
        """
        data = self._modal_frf(omega_rad_s, self._u_columns(), self._zy_rows())
        return FrequencyResponse(as_array(omega_rad_s, "omega_rad_s", ndim=1), data,
                                 ("z", "y"), ("u",), self.timebase)

    def frf_sensors(self, omega_rad_s: ArrayLike) -> FrequencyResponse:
        """Exact linear FRF from the actuator currents a1, a2, a3 to the sensors s1, s2, s3.

        Returns
        -------
        FrequencyResponse
            Shape (n_freq, 3, 3), outputs ``("s1", "s2", "s3")``, inputs ``("a1", "a2", "a3")``.
        """
        data = self._modal_frf(omega_rad_s, self.Bd[:, :, :3], self.c_sens)
        return FrequencyResponse(as_array(omega_rad_s, "omega_rad_s", ndim=1), data,
                                 ("s1", "s2", "s3"), ("a1", "a2", "a3"), self.timebase)

    def linear_model(self, *, f_max_hz: float | None = None) -> control.StateSpace:
        """Exact discrete-time linear model ``u -> [z, y]`` (same as :meth:`frf`).

        States: the modal states ``(q_r, dq_r/dt)`` followed by ``delay_samples``
        delay states.

        Parameters
        ----------
        f_max_hz : float, optional
            Keep only modes at or below this frequency in Hz (a truncated model for
            "best achievable" synthesis; no longer exact).

        Returns
        -------
        control.StateSpace
            ``dt = ts_s``, inputs ``("u",)``, outputs ``("z", "y")``.
        """
        keep = np.ones(self.modal.n_modes, dtype=bool)
        if f_max_hz is not None:
            keep = self.modal.freqs_hz <= as_positive_float(f_max_hz, "f_max_hz")
        idx = np.flatnonzero(keep)
        nm = idx.size
        nd = int(self.params.delay_samples)
        n = 2 * nm + nd
        A = np.zeros((n, n))
        for j, r in enumerate(idx):
            A[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = self.Ad[r]
        bu = self._u_columns()[idx, :, 0].reshape(-1)
        B = np.zeros((n, 1))
        if nd:
            A[: 2 * nm, 2 * nm + nd - 1] = bu  # oldest delayed input drives the plant
            for j in range(nd - 1, 0, -1):
                A[2 * nm + j, 2 * nm + j - 1] = 1.0
            B[2 * nm, 0] = 1.0
        else:
            B[: 2 * nm, 0] = bu
        C = np.zeros((2, n))
        C[:, 0 : 2 * nm : 2] = self._zy_rows()[:, idx]
        return control.ss(A, B, C, np.zeros((2, 1)), self.ts_s, inputs=["u"], outputs=["z", "y"])

    def linear_closed_loop(self, controller: control.StateSpace) -> control.StateSpace:
        """Linear closed loop of :meth:`linear_model` and ``controller`` (Fig. 4.3 / eq. (3.13)).

        Returns
        -------
        control.StateSpace
            Inputs ``("r_z", "r_y", "r_u")``, outputs ``("z", "y", "u")``, ``dt = ts_s``.
        """
        Ac, Bc, Cc, Dc = _controller_matrices(controller, self.ts_s)
        G = self.linear_model()
        A, B, C = np.asarray(G.A), np.asarray(G.B), np.asarray(G.C)
        Cz, Cy = C[0:1], C[1:2]
        Bc1, Bc2 = Bc[:, 0:1], Bc[:, 1:2]
        Dc1, Dc2 = Dc[0:1, 0:1], Dc[0:1, 1:2]
        Acl = np.block([[A - B @ Dc2 @ Cy, B @ Cc], [-Bc2 @ Cy, Ac]])
        Bcl = np.block([[B @ Dc1, B @ Dc2, B], [Bc1, Bc2, np.zeros_like(Bc1)]])
        nc = Ac.shape[0]
        Ccl = np.block([[Cz, np.zeros((1, nc))], [Cy, np.zeros((1, nc))], [-Dc2 @ Cy, Cc]])
        Dcl = np.block([[np.zeros((2, 3))], [Dc1, Dc2, np.ones((1, 1))]])
        return control.ss(Acl, Bcl, Ccl, Dcl, self.ts_s, inputs=["r_z", "r_y", "r_u"],
                          outputs=["z", "y", "u"])

    # ------------------------------------------------------------------ simulation
    def run_closed_loop(
        self,
        controller: control.StateSpace,
        r_z: ArrayLike | None = None,
        r_y: ArrayLike | None = None,
        r_u: ArrayLike | None = None,
        *,
        seed: int,
        progress: Callable[[int, int], None] | None = None,
        use_numba: bool = True,
    ) -> ClosedLoopRecord:
        """Run a closed-loop experiment on the twin, as on the real-time target.

        Parameters
        ----------
        controller : control.StateSpace
            Discrete-time, ``dt == ts_s``, one output ``u_c``.  Two inputs ordered
            ``[r_z, e_y]`` (inferential ``K = [K1 K2]``), or one input: a standard
            feedback controller, the case ``K1 = K2 = K``, i.e.
            ``u_c = K (r_z + r_y - y)``.
        r_z, r_y, r_u : array_like, shape (n,), optional
            References for z and y (m) and input disturbance (A); ``None`` means zeros.
            At least one must be given (it fixes the length).
        seed : int
            Seed of the sensor-noise generator; equal seeds give equal records.
        progress : callable, optional
            Called as ``progress(done, total)`` after every chunk of samples.
        use_numba : bool
            Use the compiled kernel (default); ``False`` runs the pure-Python loop.

        Returns
        -------
        ClosedLoopRecord

        Raises
        ------
        DataError
            Unequal lengths, NaN/inf, a continuous-time controller or one with a
            different sampling time.
        ShapeError
            Controller with other than 1 output or 1-2 inputs.
        """
        Ac, Bc, Cc, Dc = _controller_matrices(controller, self.ts_s)
        given = {k: v for k, v in (("r_z", r_z), ("r_y", r_y), ("r_u", r_u)) if v is not None}
        if not given:
            raise DataError("give at least one of r_z, r_y, r_u (it fixes the number of samples)")
        arrs = {k: as_array(v, k, ndim=1) for k, v in given.items()}
        lens = {k: a.size for k, a in arrs.items()}
        if len(set(lens.values())) != 1:
            raise DataError(f"r_z, r_y, r_u must have equal lengths, got {lens}")
        n = next(iter(lens.values()))
        sig = {k: np.ascontiguousarray(arrs.get(k, np.zeros(n)), dtype=float)
               for k in ("r_z", "r_y", "r_u")}
        p = self.params
        noise = self._noise(n, int(seed))
        # controller in real Schur form (orthogonal similarity; numerically safe)
        if Ac.shape[0]:
            T, Z = scipy.linalg.schur(Ac, output="real")
            Ac, Bc, Cc = T, Z.T @ Bc, Cc @ Z
        Ac = np.ascontiguousarray(Ac)
        Bc = np.ascontiguousarray(Bc)
        Cc = np.ascontiguousarray(Cc.reshape(-1))
        Dc = np.ascontiguousarray(Dc.reshape(-1))
        nm = self.modal.n_modes
        x = np.zeros((nm, 2))
        xc = np.zeros(Ac.shape[0])
        dbuf = np.zeros(int(p.delay_samples))
        Bu = np.ascontiguousarray(self.Bd[:, :, 0] + self.Bd[:, :, 2])
        nl = p.bracket_k3_n_m3 != 0 and p.bracket_mass_kg > 0
        n_sub = int(p.n_substeps) if nl else 0
        n_nl = int(np.sum(self.modal.freqs_hz <= p.nl_modes_max_hz))
        Bu_s = np.ascontiguousarray(self.Bd_sub[:, :, 0] + self.Bd_sub[:, :, 2])
        Bf_s = np.ascontiguousarray(self.Bd_sub[:, :, 3])
        Cs = np.ascontiguousarray(self.c_sens)
        u = np.zeros(n)
        sens = np.zeros((n, 3))
        sens_free = np.zeros((n, 3))
        tmp = np.zeros_like(xc)
        loop = _kernel.loop_nb if use_numba else _kernel.loop_py
        chunk = max(1, min(n, 200_000)) if progress is not None else max(n, 1)
        for k0 in range(0, n, chunk):
            k1 = min(n, k0 + chunk)
            loop(x, xc, dbuf, k0, k1, self.Ad, Bu, Cs, Ac, Bc, Cc, Dc,
                 sig["r_z"], sig["r_y"], sig["r_u"], noise, float(p.quantization_m),
                 n_sub, n_nl, self.Ad_sub, Bu_s, Bf_s, np.ascontiguousarray(self.c_nl),
                 float(p.bracket_k3_n_m3), self.bracket_k_n_m * float(p.bracket_k3_cap),
                 u, sens, sens_free, tmp)
            if progress is not None:
                progress(k1, n)
        return ClosedLoopRecord(
            ts_s=self.ts_s, r_z=sig["r_z"], r_y=sig["r_y"], r_u=sig["r_u"], u=u,
            y=0.5 * (sens[:, 0] + sens[:, 2]), z=sens[:, 1].copy(), sensors=sens, seed=int(seed),
            noise_free_y=0.5 * (sens_free[:, 0] + sens_free[:, 2]), noise_free_z=sens_free[:, 1].copy(),
        )

    def _noise(self, n: int, seed: int) -> NDArray[np.float64]:
        """Sensor noise (n, 3) in m: white plus first-order low-pass coloured drift."""
        p = self.params
        rng = np.random.default_rng(seed)
        out = np.zeros((n, 3))
        if p.noise_std_m > 0:
            out += p.noise_std_m * rng.standard_normal((n, 3))
        if p.drift_std_m > 0 and n:
            a = math.exp(-2 * math.pi * p.drift_corner_hz * self.ts_s)
            e = rng.standard_normal((n, 3)) * p.drift_std_m * math.sqrt(1 - a * a)
            zi = (p.drift_std_m * rng.standard_normal(3))[None, :] * a  # stationary start
            out += scipy.signal.lfilter([1.0], [1.0, -a], e, axis=0, zi=zi)[0]
        if any(p.sensor_offsets_m):
            out += np.asarray(p.sensor_offsets_m, dtype=float)[None, :]
        return out


def _controller_matrices(
    controller: object, ts_s: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Validate a controller and return ``(A, B, C, D)`` with 2 inputs ``[r_z, e_y]``."""
    if isinstance(controller, control.TransferFunction):
        controller = control.ss(controller)
    if not isinstance(controller, control.StateSpace):
        raise DataError(f"controller must be a python-control StateSpace, got {type(controller)}")
    tb = timebase_of(controller)
    if not isinstance(tb, Discrete):
        raise DataError(
            f"controller is continuous-time but the twin samples at ts_s = {ts_s} s; "
            "discretize it first (e.g. control.c2d(K, ts_s, 'tustin'))"
        )
    if not math.isclose(tb.ts_s, ts_s, rel_tol=1e-9):
        raise DataError(
            f"controller sampling time {tb.ts_s} s differs from the twin's ts_s = {ts_s} s; "
            "resample the controller at the twin's rate"
        )
    A, B, C, D = (np.asarray(m, dtype=float) for m in (controller.A, controller.B,
                                                        controller.C, controller.D))
    if C.shape[0] != 1:
        raise ShapeError(f"controller must have 1 output u_c, got {C.shape[0]}")
    if B.shape[1] == 1:
        B = np.hstack([B, B])
        D = np.hstack([D, D])
    elif B.shape[1] != 2:
        raise ShapeError(f"controller must have 1 input e_y or 2 inputs [r_z, e_y], got {B.shape[1]}")
    for nm_, m in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(m)):
            raise DataError(f"controller matrix {nm_} contains NaN or inf")
    A = A.reshape(A.shape[0], A.shape[0]) if A.size else np.zeros((0, 0))
    return A, B.reshape(A.shape[0], 2), C.reshape(1, A.shape[0]), D.reshape(1, 2)
