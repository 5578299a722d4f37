"""Loop-shaping weights of a MIMO loop, geometry-free (issue 20 item 4; thesis Sec. 4.5.1-4.5.2).

The SISO weights (:mod:`inferctl.design.weights`) shape ``Gs = Gy W1`` with the lead-lag
integrator of eq. (4.19) and set its gain for ``|W1 Gy| = 1`` at the target crossover (eq. 4.18).
For ``m`` inputs and ``p <= m`` measured outputs the shaping filter becomes ``m x m``::

    W1 = [D  N] blkdiag(w_1, ..., w_p, c I_{m-p}),        u = W1 u_s,

built from the measured FRF alone (no geometry of the actuators and sensors):

* **Static decoupling** ``D`` (:func:`static_decoupling`, ``m x p``): the FRF ``Gy`` averaged
  over the lowest lines, rotated by the common phase ``phi`` that makes it most real
  (``phi = arg(sum_ij G_ij^2) / 2``, the maximizer of ``||Re(e^{-j phi} G)||_F``, chosen in
  ``(-pi/2, pi/2]``), and its real part ``G0``: the nearest real matrix (Frobenius norm) to
  ``e^{-j phi} Gy(j w0)``.  ``D = G0^+`` (Moore-Penrose: the minimum-norm right inverse for
  ``m >= p``), so ``Gy(j w0) D ~ e^{j phi} I``: the loops are decoupled at low frequency, where
  the integrators of ``W1`` act and a mechanical plant is quasi-static (spring line, phase near
  0) or a mass line (phase near -pi, removed by ``phi``).  Why this and not an SVD alignment at
  the crossover: the static decoupling needs only the well-measured low-frequency lines, it is
  real (a static matrix, no added dynamics), and it makes ``Gy D`` diagonally dominant exactly
  where the integral action of the loops has to be decoupled; near the crossover the
  H-infinity synthesis itself handles the coupling (the weights only set the loop shape).
* **Per-loop weights** ``w_i``: the eq. (4.19) lead-lag integrator (corrected order, see
  :class:`~inferctl.design.weights.LeadLagIntegrator`) with its gain set by the SISO rule
  ``|w_i (Gy D)_ii| = 1`` at the target crossover (:meth:`LeadLagIntegrator.with_gain_at` and
  :func:`~inferctl.design.kexp.gy_magnitude_at`).
* **Over-actuation** (``m > p``): the ``m - p`` input directions ``N`` (orthonormal, the null
  space of ``G0``) do not move ``y`` at low frequency.  They get a *static* weight ``c`` (no
  integrator: ``Gy N ~ 0`` at DC, so an integrator there would be an undetectable marginal mode
  and the problem ill posed), equal to ``null_scale`` times the geometric mean over the loops of
  ``||D e_i|| |w_i(j w_c)|``, the size of the actuator vector per unit shaped input of loop ``i``
  at the crossover.  Since every H-infinity problem here penalizes the shaped input ``u_s``
  (the ``u`` rows of eq. 3.4, 3.12), this penalizes the actuator effort in the null space by
  ``1/c`` at all frequencies, the loops' effort by ``1/|w_i|``: at the crossover the same, so
  the synthesis uses the extra direction where it buys performance (``z``, or ``y`` above DC)
  and no integral action is asked of it.  ``W1`` is square and invertible on ``j w != 0``.

The matrix weights on vector signals (Sec. 4.5.2 for scalars): ``Tr`` is the SISO filter on every
performance variable (``q x q`` diagonal), ``V = diag(beta1 I_q, I_p, I_m)`` on
``[r_z; r_y; r_u]`` and ``W = diag(beta2 I_q, I_p, I_m)`` on ``[e_z; y; u]``; ``alpha`` scales
``Gz``.  Parameters are in Hz; frequencies inside are rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl._checks import as_positive_float
from inferctl.design.kexp import gy_magnitude_at
from inferctl.design.weights import LeadLagIntegrator, check_weight, tr_filter
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import timebase_of

__all__ = ["MimoWeights", "StaticDecoupling", "mimo_weights_for_plant", "static_decoupling"]

# Largest accepted condition number of the real low-frequency approximation G0.
_MAX_COND = 1e8


def _default_loop() -> LeadLagIntegrator:
    return LeadLagIntegrator(1.0, 20.0, 180.0, 15.0, 480.0).with_gain_at(60.0)


@dataclass(frozen=True, eq=False)
class StaticDecoupling:
    """A real static decoupling of ``Gy`` at low frequency (:func:`static_decoupling`).

    Attributes
    ----------
    matrix : ndarray, shape (m, p)
        ``D = G0^+``: ``Gy(j w0) D ~ e^{j phase_rad} I`` (A per m for a displacement plant).
    null_basis : ndarray, shape (m, m - p)
        Orthonormal basis of the null space of ``G0`` (empty for ``m = p``).
    f_hz : float
        Mean frequency (Hz) of the lines averaged into ``Gy(j w0)``.
    phase_rad : float
        Common phase removed before taking the real part, in ``(-pi/2, pi/2]``.
    imag_ratio : float
        ``||Im(e^{-j phi} G)||_F / ||Re(e^{-j phi} G)||_F``: how far from real the FRF is
        (small: the static approximation is good).
    condition : float
        Condition number of ``G0`` (ratio of its extreme singular values).
    """

    matrix: NDArray[np.float64]
    null_basis: NDArray[np.float64]
    f_hz: float
    phase_rad: float
    imag_ratio: float
    condition: float


def _measured(frf: FrequencyResponse, n_y: int | None) -> NDArray[np.complex128]:
    data = np.asarray(frf.data)
    p = data.shape[1] if n_y is None else int(n_y)
    if not 1 <= p <= data.shape[1]:
        raise ShapeError(f"n_y = {n_y} must lie in 1..{data.shape[1]} (outputs of the FRF)")
    return data[:, data.shape[1] - p:, :]


def static_decoupling(frf: FrequencyResponse, *, n_y: int | None = None,
                      n_lines: int = 3) -> StaticDecoupling:
    """Real static decoupling of the measured ``Gy`` at its lowest lines (module docstring).

    Parameters
    ----------
    frf : FrequencyResponse
        The plant FRF, outputs ``[z; y]`` (or ``y`` alone) by ``m`` inputs; lines at 0 rad/s
        are skipped.
    n_y : int, optional
        The last ``n_y`` outputs are the measured ``y`` (default: all outputs).
    n_lines : int
        Number of lowest lines averaged into ``Gy(j w0)``.

    Returns
    -------
    StaticDecoupling
        ``D``, the null space and the diagnostics.

    Raises
    ------
    ShapeError
        More measured outputs than inputs, or a bad ``n_y``.
    DataError
        Too few lines, non-finite data, or ``G0`` of condition above 1e8 (a measured output
        that no input moves statically, or two equal ones).
    """
    gy = _measured(frf, n_y)
    p, m = gy.shape[1:]
    if p > m:
        raise ShapeError(f"static decoupling needs p <= m (measured outputs <= inputs), got "
                         f"p = {p}, m = {m}")
    keep = np.flatnonzero(frf.omega_rad_s > 0)
    if int(n_lines) < 1 or keep.size < int(n_lines):
        raise DataError(f"n_lines = {n_lines} must lie in 1..{keep.size} (lines above 0 Hz)")
    sel = keep[: int(n_lines)]
    g = gy[sel].mean(axis=0)
    if not np.all(np.isfinite(g)):
        raise DataError("the FRF has non-finite values at its lowest lines")
    phi = 0.5 * float(np.angle(np.sum(g * g)))  # in (-pi/2, pi/2]
    rot = g * np.exp(-1j * phi)
    g0 = rot.real
    sv = np.linalg.svd(g0, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    if not cond <= _MAX_COND:
        raise DataError(f"the low-frequency plant Re(e^-j phi Gy) has condition {cond:.3g} "
                        f"(> {_MAX_COND:.0e}): an output is not moved statically by the inputs")
    _, _, vt = np.linalg.svd(g0)
    null = np.ascontiguousarray(vt[p:].T)
    ratio = float(np.linalg.norm(rot.imag) / np.linalg.norm(g0))
    f_hz = float(np.mean(frf.omega_rad_s[sel]) / (2 * math.pi))
    return StaticDecoupling(np.linalg.pinv(g0), null, f_hz, phi, ratio, cond)


@dataclass(frozen=True, eq=False)
class MimoWeights:
    """Weights of the MIMO four- and nine-block problems (module docstring), Hz parameters.

    Parameters
    ----------
    decoupler : array_like, shape (m, p)
        Static decoupling ``D`` (:func:`static_decoupling`), real.
    loops : tuple of LeadLagIntegrator
        The ``p`` loop weights ``w_i`` (eq. 4.19, corrected).
    null_basis : array_like, shape (m, m - p), optional
        Extra input directions ``N`` (over-actuation); default none (``m = p``).
    null_gain : float
        Static weight ``c`` of the extra directions (> 0; unused for ``m = p``).
    alpha : float
        Scaling of ``Gz`` (eq. 4.20); ``Tr`` is multiplied by it.
    tr_fb_hz : float
        Corner ``fb`` (Hz) of ``Tr`` on every performance variable (Sec. 4.5.2).
    beta1, beta2 : float
        ``V = diag(beta1 I_q, I_p, I_m)``, ``W = diag(beta2 I_q, I_p, I_m)``.
    prewarp_hz : float, optional
        Prewarping frequency of the Tustin discretization.
    """

    decoupler: NDArray[np.float64]
    loops: tuple[LeadLagIntegrator, ...]
    null_basis: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    null_gain: float = 1.0
    alpha: float = 1.0
    tr_fb_hz: float = 60.0
    beta1: float = 1.25
    beta2: float = 1.25
    prewarp_hz: float | None = None

    def __post_init__(self) -> None:
        dec = np.atleast_2d(np.asarray(self.decoupler, dtype=float))
        if dec.ndim != 2 or not np.all(np.isfinite(dec)):
            raise ShapeError(f"decoupler must be a finite real m x p matrix, got {dec.shape}")
        m, p = dec.shape
        loops = tuple(self.loops)
        if len(loops) != p or not all(isinstance(w, LeadLagIntegrator) for w in loops):
            raise ShapeError(f"loops must be {p} LeadLagIntegrator weights (one per column of "
                             f"the decoupler), got {len(loops)}")
        null = np.asarray(self.null_basis, dtype=float)
        null = null.reshape(m, m - p) if null.size == 0 else null
        if null.shape != (m, m - p):
            raise ShapeError(f"null_basis must be m x (m - p) = {m}x{m - p}, got {null.shape}")
        full = np.hstack([dec, null])
        if m and np.linalg.matrix_rank(full) < m:
            raise DataError("[decoupler, null_basis] must be invertible (the null basis must "
                            "complete the decoupler's columns)")
        for name in ("null_gain", "alpha", "tr_fb_hz", "beta1", "beta2"):
            as_positive_float(getattr(self, name), name)
        if self.prewarp_hz is not None:
            as_positive_float(self.prewarp_hz, "prewarp_hz")
        object.__setattr__(self, "decoupler", dec)
        object.__setattr__(self, "null_basis", null)
        object.__setattr__(self, "loops", loops)

    # ------------------------------------------------------------------ sizes
    @property
    def n_inputs(self) -> int:
        """``m``, the number of plant inputs (and of shaped inputs)."""
        return int(self.decoupler.shape[0])

    @property
    def n_measured(self) -> int:
        """``p``, the number of measured outputs (loops)."""
        return int(self.decoupler.shape[1])

    # ------------------------------------------------------------------ W1
    def output_matrix(self) -> NDArray[np.float64]:
        """``[D  N]`` (m x m): the static part of ``W1``."""
        return np.hstack([self.decoupler, self.null_basis])

    def w1_ss(self, ts_s: float | None = None) -> control.StateSpace:
        """``W1 = [D N] blkdiag(w_1..w_p, c I)`` (m x m), continuous or Tustin at ``ts_s``.

        Parameters
        ----------
        ts_s : float, optional
            Sampling time (s) of the Tustin discretization (``None``: continuous).

        Returns
        -------
        control.StateSpace
            Inputs ``u_s`` (m), outputs ``u`` (m); the integrators of the loop weights are its
            only poles on the stability boundary.
        """
        m, p = self.n_inputs, self.n_measured
        parts = [ss_data(w.ss(ts_s, prewarp_hz=self.prewarp_hz)) for w in self.loops]
        ns = [a.shape[0] for a, _, _, _ in parts]
        n = sum(ns)
        A, B, C = np.zeros((n, n)), np.zeros((n, m)), np.zeros((m, n))
        Dg = np.zeros((m, m))
        k = 0
        for i, (a, b, c, d) in enumerate(parts):
            A[k:k + ns[i], k:k + ns[i]] = a
            B[k:k + ns[i], i] = b[:, 0]
            C[i, k:k + ns[i]] = c[0]
            Dg[i, i] = d[0, 0]
            k += ns[i]
        Dg[p:, p:] = self.null_gain * np.eye(m - p)
        M = self.output_matrix()
        sys = control.ss(A, B, M @ C, M @ Dg, ts_s if ts_s is not None else 0)
        check_weight(sys, "W1", allow_integrator=True)
        return sys

    def w1_freqresp(self, omega_rad_s: NDArray[np.float64], ts_s: float | None = None
                    ) -> NDArray[np.complex128]:
        """``W1`` on a grid in rad/s, shape ``(F, m, m)`` (continuous exact, or the Tustin filter)."""
        w = np.asarray(omega_rad_s, dtype=float)
        m, p = self.n_inputs, self.n_measured
        diag = np.zeros((w.size, m, m), dtype=complex)
        for i, wi in enumerate(self.loops):
            if ts_s is None:
                diag[:, i, i] = wi.freqresp(w)
            else:
                sys = wi.ss(ts_s, prewarp_hz=self.prewarp_hz)
                diag[:, i, i] = np.asarray(sys(np.exp(1j * w * ts_s))).reshape(-1)
        idx = np.arange(p, m)
        diag[:, idx, idx] = self.null_gain
        return np.asarray(self.output_matrix()[None] @ diag, dtype=complex)

    # ------------------------------------------------------------------ Tr, V, W
    def tr_ss(self, n_z: int, ts_s: float | None = None) -> control.StateSpace:
        """``Tr I_q`` (not multiplied by ``alpha``): the SISO filter on each of ``n_z`` outputs."""
        sec = tr_filter(self.tr_fb_hz, ts_s, prewarp_hz=self.prewarp_hz)
        check_weight(sec, "Tr")
        out = sec
        for _ in range(int(n_z) - 1):
            out = control.append(out, sec)
        return out

    def tr_freqresp(self, omega_rad_s: NDArray[np.float64], ts_s: float | None = None
                    ) -> NDArray[np.complex128]:
        """Scalar ``Tr`` on a grid in rad/s (the same on every performance variable)."""
        w = np.asarray(omega_rad_s, dtype=float)
        pts = np.exp(1j * w * ts_s) if ts_s is not None else 1j * w
        sys = tr_filter(self.tr_fb_hz, ts_s, prewarp_hz=self.prewarp_hz)
        return np.asarray(sys(pts)).reshape(-1)

    def W_matrix(self, n_z: int) -> NDArray[np.float64]:
        """``W = diag(beta2 I_q, I_p, I_m)`` on ``[e_z; y; u]``."""
        return np.diag([self.beta2] * int(n_z) + [1.0] * (self.n_measured + self.n_inputs))

    def V_matrix(self, n_z: int) -> NDArray[np.float64]:
        """``V = diag(beta1 I_q, I_p, I_m)`` on ``[r_z; r_y; r_u]``."""
        return np.diag([self.beta1] * int(n_z) + [1.0] * (self.n_measured + self.n_inputs))


def _loop_magnitude(plant: FrequencyResponse | control.LTI, dec: NDArray, i: int, n_y: int,
                    f_hz: float) -> float:
    """``|(Gy D)_ii|`` at ``f_hz``: model evaluated there, or FRF interpolated in log-magnitude."""
    if isinstance(plant, FrequencyResponse):
        gy = _measured(plant, n_y)
        gii = (gy @ dec)[:, i, i][:, None, None]
        return gy_magnitude_at(FrequencyResponse(plant.omega_rad_s, gii, timebase=plant.timebase),
                               f_hz)
    tb = timebase_of(plant)
    g = np.asarray(plant(tb.point(2 * math.pi * f_hz))).reshape(plant.noutputs, plant.ninputs)
    return float(abs((g[plant.noutputs - n_y:] @ dec)[i, i]))


def mimo_weights_for_plant(
    frf: FrequencyResponse,
    *,
    n_y: int,
    bandwidth_hz: float | tuple[float, ...] = 60.0,
    base: LeadLagIntegrator | None = None,
    model: control.LTI | None = None,
    n_lines: int = 3,
    null_scale: float = 0.03,
    alpha: float = 1.0,
    tr_fb_hz: float = 60.0,
    beta1: float = 1.25,
    beta2: float = 1.25,
    prewarp_hz: float | None = None,
) -> MimoWeights:
    """Weights of a MIMO loop from its measured FRF (module docstring).

    Parameters
    ----------
    frf : FrequencyResponse
        Plant FRF ``u -> [z; y]`` (``q + p`` by ``m``): the decoupling uses its lowest lines.
    n_y : int
        Number of measured outputs ``p`` (the last rows).
    bandwidth_hz : float or tuple of float
        Target crossover (Hz) of every loop (or one per loop): ``|w_i (Gy D)_ii| = 1`` there.
    base : LeadLagIntegrator, optional
        Shape of the loop weights (default: 20, 180, 15, 480 Hz, Sec. 4.5.2); only the gain is
        reset.
    model : control.LTI, optional
        A model ``u -> [z; y]`` to take ``(Gy D)_ii`` at the crossover from (default: the FRF,
        interpolated in log-magnitude as :func:`~inferctl.design.kexp.gy_magnitude_at`).
    n_lines : int
        Lowest lines averaged for the decoupling.
    null_scale : float
        Factor on the static weight of the extra input directions (over-actuation).
    alpha, tr_fb_hz, beta1, beta2, prewarp_hz
        As :class:`MimoWeights`.

    Returns
    -------
    MimoWeights
        The weights.
    """
    dec = static_decoupling(frf, n_y=n_y, n_lines=n_lines)
    p = dec.matrix.shape[1]
    bws = (bandwidth_hz,) * p if isinstance(bandwidth_hz, (int, float)) else tuple(bandwidth_hz)
    if len(bws) != p:
        raise ShapeError(f"bandwidth_hz must be one value or {p} values, got {len(bws)}")
    shape = base if base is not None else _default_loop()
    src = model if model is not None else frf
    loops = []
    for i, f in enumerate(bws):
        mag = _loop_magnitude(src, dec.matrix, i, p, as_positive_float(f, "bandwidth_hz"))
        if not (math.isfinite(mag) and mag > 0):
            raise DataError(f"|(Gy D)_{i}{i}| at {f} Hz is {mag}; cannot set the loop gain")
        loops.append(shape.with_gain_at(f, 1.0 / mag))
    scale = as_positive_float(null_scale, "null_scale")
    sizes = [np.linalg.norm(dec.matrix[:, i]) * abs(complex(w.freqresp(2 * math.pi * f)))
             for i, (w, f) in enumerate(zip(loops, bws, strict=True))]
    c = scale * float(np.exp(np.mean(np.log(sizes))))
    return MimoWeights(dec.matrix, tuple(loops), dec.null_basis, c, alpha, tr_fb_hz, beta1,
                       beta2, prewarp_hz)

