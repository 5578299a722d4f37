"""Weighting filters of the loop-shaping design (thesis Sec. 4.5.1-4.5.2).

Parameters are given in Hz (user-facing); every builder converts to rad/s inside.

* :class:`LeadLagIntegrator` -- the structure of eq. (4.19) *as intended*: a lead-lag,
  an integrator with its zero at ``fi`` and a first-order roll-off at ``fr``::

      k * (s/wz + 1)/(s/wp + 1) * (s/wi + 1)/s * 1/(s/wr + 1),     w = 2*pi*f.

  The printed eq. (4.19) swaps the integrator-zero and roll-off factors (it writes
  ``1/(s/wi + 1)`` and ``(s/wr + 1)/s``); with the printed order the roll-off would be a
  zero at ``fr`` and the filter would not roll off.  The corrected form is used for both
  the experimental controller ``K_exp`` and the shaping filter ``W1``.
* :class:`Weights` -- ``W1`` (eq. 4.18, 4.20), the scaling ``alpha`` of ``Gz`` (eq. 4.20),
  the reference filter ``Tr`` (Sec. 4.5.2, Fig. 4.8) and the scalings ``beta1``, ``beta2``
  of ``V = diag(beta1, 1, 1)`` and ``W = diag(beta2, 1, 1)`` (Sec. 4.5.2).

``Tr`` is ``1/((s/wb)^2 + s/wb + 1)^3`` with ``wb = 2*pi*fb``: the thesis writes the
second-order factor as ``1/(2 pi fb)^2 s^2 + 1/(2 pi fb) s + 1``, which is the same
polynomial (a 60 Hz low-pass with damping ratio 0.5, cubed: sixth-order roll-off).

Discretization: every builder takes ``ts_s``; with ``ts_s`` given the continuous filter
is mapped by the Tustin (bilinear) transform ``s = 2/ts_s (z-1)/(z+1)``, without
prewarping unless :attr:`Weights.prewarp_hz` (or the ``prewarp_hz`` argument) is set, in
which case the transform is prewarped so that the response at that frequency is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import control
import numpy as np
from numpy.typing import NDArray
from scipy import linalg

from inferctl._checks import as_positive_float
from inferctl.design.tracking import TrackingSpec
from inferctl.errors import AssumptionError, DataError, ShapeError

__all__ = [
    "LeadLagIntegrator",
    "Weights",
    "check_weight",
    "default_w1",
    "discretize",
    "tr_filter",
]


def _w(f_hz: float) -> float:
    return 2.0 * math.pi * f_hz


@dataclass(frozen=True)
class LeadLagIntegrator:
    """Lead-lag, integrator (with zero) and first-order roll-off: eq. (4.19), corrected.

    ``C(s) = gain * (s/wz + 1)/(s/wp + 1) * (s/wi + 1)/s * 1/(s/wr + 1)`` with
    ``w* = 2*pi*f*_hz``.  Asymptotes: ``gain/s`` at low frequency (integrator);
    ``gain * wp * wr / (wz * wi * s)`` at high frequency (relative degree 1).

    Parameters
    ----------
    gain : float
        The gain ``k`` (units of the controller, e.g. A/m); > 0.
    fz_hz, fp_hz : float
        Lead zero and lead pole in Hz.
    fi_hz : float
        Zero of the integrator in Hz (integral action below ``fi_hz``).
    fr_hz : float
        First-order roll-off pole in Hz.
    """

    gain: float = 1.0
    fz_hz: float = 20.0
    fp_hz: float = 180.0
    fi_hz: float = 15.0
    fr_hz: float = 480.0

    def __post_init__(self) -> None:
        for name in ("gain", "fz_hz", "fp_hz", "fi_hz", "fr_hz"):
            as_positive_float(getattr(self, name), name)

    # ------------------------------------------------------------------ evaluation
    def unit_gain(self) -> LeadLagIntegrator:
        """Return the same filter with ``gain = 1``."""
        return replace(self, gain=1.0)

    def freqresp(self, omega_rad_s: NDArray[np.float64] | float) -> NDArray[np.complex128]:
        """Exact continuous-time response at ``s = j*omega_rad_s`` (rad/s)."""
        s = 1j * np.asarray(omega_rad_s, dtype=float)
        wz, wp, wi, wr = (_w(f) for f in (self.fz_hz, self.fp_hz, self.fi_hz, self.fr_hz))
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.gain * (s / wz + 1) / (s / wp + 1) * (s / wi + 1) / s / (s / wr + 1)

    def with_gain_at(self, f_hz: float, magnitude: float = 1.0) -> LeadLagIntegrator:
        """Return the filter scaled so that ``|C(j 2 pi f_hz)| = magnitude``."""
        f = as_positive_float(f_hz, "f_hz")
        mag = as_positive_float(magnitude, "magnitude")
        m0 = float(abs(self.unit_gain().freqresp(_w(f))))
        return replace(self, gain=mag / m0)

    def ss(self, ts_s: float | None = None, *, prewarp_hz: float | None = None) -> control.StateSpace:
        """State-space realization, continuous or Tustin-discretized at ``ts_s``.

        Built as a cascade of well-scaled first-order sections (lead-lag, integrator with
        zero, roll-off), so that no polynomial coefficients in powers of ``1/w`` appear.
        See the module docstring for the discretization (Tustin, optional prewarping).
        """
        wz, wp, wi, wr = (_w(f) for f in (self.fz_hz, self.fp_hz, self.fi_hz, self.fr_hz))
        lead = control.ss([[-wp]], [[wp]], [[(wz - wp) / wz]], [[wp / wz]])
        integ = control.ss([[0.0]], [[wi]], [[1.0 / wi]], [[1.0 / wi]])
        roll = control.ss([[-wr]], [[wr]], [[self.gain]], [[0.0]])
        sys = _balance_states(control.series(lead, integ, roll))
        return sys if ts_s is None else discretize(sys, ts_s, prewarp_hz=prewarp_hz)

    def tf(self, ts_s: float | None = None, *, prewarp_hz: float | None = None) -> control.TransferFunction:
        """Transfer function, continuous (``ts_s=None``) or Tustin-discretized at ``ts_s``."""
        if ts_s is None:
            wz, wp, wi, wr = (_w(f) for f in (self.fz_hz, self.fp_hz, self.fi_hz, self.fr_hz))
            num = self.gain * np.polymul([1 / wz, 1.0], [1 / wi, 1.0])
            den = np.polymul(np.polymul([1 / wp, 1.0], [1.0, 0.0]), [1 / wr, 1.0])
            return control.tf(num, den)
        return control.tf(self.ss(ts_s, prewarp_hz=prewarp_hz))


def _balance_states(sys: control.StateSpace) -> control.StateSpace:
    """Diagonal state similarity that balances the rows/columns of ``[[A, B], [C, 0]]``."""
    n = sys.nstates
    if n == 0:
        return sys
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    big = np.block([[A, B], [C, np.zeros((C.shape[0], B.shape[1]))]])
    _, (scale, _perm) = linalg.matrix_balance(big, permute=False, separate=True)
    t = scale[:n] / scale[n] if B.shape[1] == 1 else scale[:n]
    return control.ss(A * t[None, :] / t[:, None], B / t[:, None], C * t[None, :], D, sys.dt)


def default_w1() -> LeadLagIntegrator:
    """``W1`` of Sec. 4.5.2 (20, 180, 15, 480 Hz) with unit gain at 60 Hz.

    The thesis sets the gain for a 60 Hz crossover of ``|W1 Gy|``; without a plant the
    default is ``|W1(j 2 pi 60)| = 1``.  Use :meth:`Weights.for_plant` to set the gain
    from a plant model.

    Returns
    -------
    LeadLagIntegrator
        The weight.
    """
    return LeadLagIntegrator(1.0, 20.0, 180.0, 15.0, 480.0).with_gain_at(60.0)


def tr_filter(
    fb_hz: float, ts_s: float | None = None, *, prewarp_hz: float | None = None
) -> control.StateSpace:
    """Return ``Tr = 1/((s/wb)^2 + s/wb + 1)^3``, ``wb = 2 pi fb_hz`` (Sec. 4.5.2, Fig. 4.8).

    A cascade of three well-scaled second-order sections ``wb^2/(s^2 + wb s + wb^2)``;
    Tustin-discretized at ``ts_s`` if given.

    Parameters
    ----------
    fb_hz : float
        Bandwidth (Hz).
    ts_s : float, optional
        Sampling time (s) of the Tustin discretization.
    prewarp_hz : float, optional
        Prewarping frequency (Hz) of the discretization.

    Returns
    -------
    control.StateSpace
        The filter.
    """
    wb = _w(as_positive_float(fb_hz, "fb_hz"))
    sec = control.ss([[0.0, wb], [-wb, -wb]], [[0.0], [wb]], [[1.0, 0.0]], [[0.0]])
    sys = control.series(sec, sec, sec)
    return sys if ts_s is None else discretize(sys, ts_s, prewarp_hz=prewarp_hz)


def discretize(sys: control.LTI, ts_s: float, *, prewarp_hz: float | None = None) -> control.LTI:
    """Tustin (bilinear) discretization at ``ts_s`` (s); prewarped at ``prewarp_hz`` if given.

    Parameters
    ----------
    sys : control.LTI
        Continuous-time system.
    ts_s : float
        Sampling time (s).
    prewarp_hz : float, optional
        Frequency (Hz) at which the discrete response equals the continuous one.

    Returns
    -------
    control.LTI
        The discrete system (same type as ``sys``).

    Raises
    ------
    DataError
        If the system is already discrete, or ``prewarp_hz`` is not below the Nyquist frequency.
    """
    ts = as_positive_float(ts_s, "ts_s")
    if getattr(sys, "dt", 0) not in (0, None):
        raise DataError(f"discretize expects a continuous-time system, got dt={sys.dt}")
    a = 2.0 / ts
    if prewarp_hz is not None:
        f = as_positive_float(prewarp_hz, "prewarp_hz")
        if f >= 0.5 / ts:
            raise DataError(
                f"prewarp_hz={f} Hz must lie below the Nyquist frequency {0.5 / ts} Hz"
            )
        a = _w(f) / math.tan(_w(f) * ts / 2.0)
    tf_in = isinstance(sys, control.TransferFunction)
    ssys = control.ss(sys)
    n = ssys.nstates
    A = np.asarray(ssys.A, dtype=float).reshape(n, n)
    B = np.asarray(ssys.B, dtype=float).reshape(n, ssys.ninputs)
    C = np.asarray(ssys.C, dtype=float).reshape(ssys.noutputs, n)
    D = np.asarray(ssys.D, dtype=float).reshape(ssys.noutputs, ssys.ninputs)
    # s = a (z - 1)/(z + 1): balanced bilinear realization
    M = np.linalg.inv(a * np.eye(n) - A) if n else np.zeros((0, 0))
    r = math.sqrt(2.0 * a)
    out = control.ss(M @ (a * np.eye(n) + A), r * M @ B, r * C @ M, D + C @ M @ B, ts)
    return control.tf(out) if tf_in else out


def _poles(sys: control.LTI) -> NDArray[np.complex128]:
    return np.atleast_1d(np.asarray(control.poles(sys), dtype=complex))


def check_weight(
    sys: control.LTI,
    name: str,
    *,
    require_stable: bool = True,
    allow_integrator: bool = False,
    tol: float = 1e-9,
) -> None:
    """Check that a weight is proper and (where required) stable.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        The weight.
    name : str
        Name for messages (``"Tr"``, ``"W1"`` ...).
    require_stable : bool
        Reject poles outside the open stability region (``Re p < 0`` continuous,
        ``|p| < 1`` discrete).
    allow_integrator : bool
        Accept poles at ``s = 0`` / ``z = 1`` (``W1`` may contain the integrator of the
        loop shape, Sec. 4.5.1); any other pole on or outside the boundary is rejected.
    tol : float
        Tolerance on the boundary.

    Raises
    ------
    AssumptionError
        ``"proper weight"`` for an improper transfer function (degree of the numerator
        above that of the denominator); ``"stable weight"`` for an unstable pole (printed).
    """
    if isinstance(sys, control.TransferFunction):
        for i in range(sys.noutputs):
            for j in range(sys.ninputs):
                num = np.trim_zeros(np.atleast_1d(sys.num[i][j]), "f")
                den = np.trim_zeros(np.atleast_1d(sys.den[i][j]), "f")
                if len(num) > len(den):
                    raise AssumptionError(
                        "proper weight",
                        f"{name} is improper: numerator degree {len(num) - 1} > denominator "
                        f"degree {len(den) - 1} (entry {i},{j}); add roll-off poles",
                    )
    elif not isinstance(sys, control.StateSpace):
        raise ShapeError(f"{name} must be a python-control TransferFunction or StateSpace, got {type(sys)}")
    if not require_stable:
        return
    discrete = getattr(sys, "dt", 0) not in (0, None)
    for p in _poles(sys):
        at_integrator = abs(p - 1) < 1e-6 if discrete else abs(p) < 1e-9
        if allow_integrator and at_integrator:
            continue
        bad = abs(p) >= 1 - tol if discrete else p.real >= -tol
        if bad:
            where = "on or outside the unit circle" if discrete else "in the closed right half plane"
            raise AssumptionError(
                "stable weight",
                f"{name} has a pole at {p:.6g} {where}; weights must be stable"
                + (" (only an integrator is allowed)" if allow_integrator else ""),
            )


@dataclass(frozen=True)
class Weights:
    """All weights of the four- and nine-block problems (Sec. 4.5.2), Hz parameters.

    Parameters
    ----------
    w1 : LeadLagIntegrator or control.LTI
        Input shaping filter ``W1`` (eq. 4.18, 4.20).  Default :func:`default_w1` (unit
        gain at 60 Hz); :meth:`for_plant` sets the gain for a 60 Hz crossover of
        ``|W1 Gy|`` as in the thesis.  A continuous-time python-control SISO system is
        accepted too (it may have an integrator; it must be proper).
    alpha : float
        Scaling of ``Gz`` in the shaped plant (eq. 4.20); ``Tr`` is multiplied by it.
    tr_fb_hz : float
        Corner frequency ``fb`` of the reference filter ``Tr`` (Hz).
    beta1, beta2 : float
        ``V = diag(beta1, 1, 1)`` (inputs ``[r_z, r_y, r_u]``) and
        ``W = diag(beta2, 1, 1)`` (outputs ``[e_z, y, u]``).
    prewarp_hz : float, optional
        Prewarping frequency of the Tustin discretization (default: none).
    tracking : TrackingSpec, optional
        ``None``: the thesis's nine-block criterion (3.14).  Given: the tracking criterion of
        :mod:`inferctl.design.tracking` (reference weight ``W_r`` on ``r_z`` and the ``y``
        reference model ``kappa Tr``); the four-block problem is unchanged.
    """

    w1: LeadLagIntegrator | control.LTI = field(default_factory=default_w1)
    alpha: float = 1.0
    tr_fb_hz: float = 60.0
    beta1: float = 1.25
    beta2: float = 1.25
    prewarp_hz: float | None = None
    tracking: TrackingSpec | None = None

    def __post_init__(self) -> None:
        for name in ("alpha", "tr_fb_hz", "beta1", "beta2"):
            as_positive_float(getattr(self, name), name)
        if self.prewarp_hz is not None:
            as_positive_float(self.prewarp_hz, "prewarp_hz")
        if not isinstance(self.w1, LeadLagIntegrator):
            if not isinstance(self.w1, (control.TransferFunction, control.StateSpace)):
                raise ShapeError(
                    f"w1 must be a LeadLagIntegrator or a python-control system, got {type(self.w1)}"
                )
            if (self.w1.ninputs, self.w1.noutputs) != (1, 1):
                raise ShapeError(f"w1 must be SISO, got {self.w1.noutputs}x{self.w1.ninputs}")
            if getattr(self.w1, "dt", 0) not in (0, None):
                raise DataError("w1 must be given in continuous time; it is discretized by the builders")
            check_weight(self.w1, "W1", allow_integrator=True)

    # ------------------------------------------------------------------ builders
    def w1_tf(self, ts_s: float | None = None) -> control.TransferFunction:
        """``W1`` as a transfer function, continuous or Tustin at ``ts_s`` (module docstring)."""
        if isinstance(self.w1, LeadLagIntegrator):
            return self.w1.tf(ts_s, prewarp_hz=self.prewarp_hz)
        return control.tf(self.w1_ss(ts_s))

    def w1_ss(self, ts_s: float | None = None) -> control.StateSpace:
        """``W1`` as a state-space system (integrator allowed), checked proper."""
        if isinstance(self.w1, LeadLagIntegrator):
            sys = self.w1.ss(ts_s, prewarp_hz=self.prewarp_hz)
        else:
            sys = control.ss(self.w1)
            sys = sys if ts_s is None else discretize(sys, ts_s, prewarp_hz=self.prewarp_hz)
        check_weight(sys, "W1", allow_integrator=True)
        return sys

    def w1_freqresp(
        self, omega_rad_s: NDArray[np.float64], ts_s: float | None = None
    ) -> NDArray[np.complex128]:
        """Response of ``W1`` on a grid in rad/s (exact continuous, or of the Tustin filter)."""
        w = np.asarray(omega_rad_s, dtype=float)
        if ts_s is None and isinstance(self.w1, LeadLagIntegrator):
            return self.w1.freqresp(w)
        sys = self.w1_ss(ts_s)
        pts = np.exp(1j * w * ts_s) if ts_s is not None else 1j * w
        return np.asarray(sys(pts)).reshape(-1)

    def tr_ss(self, ts_s: float | None = None) -> control.StateSpace:
        """Return ``Tr`` (not multiplied by ``alpha``) in state space, checked stable."""
        sys = tr_filter(self.tr_fb_hz, ts_s, prewarp_hz=self.prewarp_hz)
        check_weight(sys, "Tr")
        return sys

    def tr_tf(self, ts_s: float | None = None) -> control.TransferFunction:
        """Return ``Tr`` as a transfer function, continuous or Tustin at ``ts_s``."""
        return control.tf(self.tr_ss(ts_s))

    def tr_freqresp(
        self, omega_rad_s: NDArray[np.float64], ts_s: float | None = None
    ) -> NDArray[np.complex128]:
        """Response of ``Tr`` on a grid in rad/s."""
        w = np.asarray(omega_rad_s, dtype=float)
        pts = np.exp(1j * w * ts_s) if ts_s is not None else 1j * w
        return np.asarray(self.tr_ss(ts_s)(pts)).reshape(-1)

    def wr_ss(self, ts_s: float | None = None) -> control.StateSpace:
        """Return the reference weight ``W_r`` (static one for the thesis criterion), Tustin at ``ts_s``."""
        if self.tracking is None:
            return control.ss([], [], [], [[1.0]], ts_s if ts_s is not None else 0)
        sys = self.tracking.wr_continuous()
        out = sys if ts_s is None else discretize(sys, ts_s, prewarp_hz=self.prewarp_hz)
        check_weight(out, "W_r")
        return out

    def wr_freqresp(
        self, omega_rad_s: NDArray[np.float64], ts_s: float | None = None
    ) -> NDArray[np.complex128]:
        """Return the response of ``W_r`` on a grid in rad/s (ones for the thesis criterion)."""
        w = np.asarray(omega_rad_s, dtype=float)
        if self.tracking is None:
            return np.ones(w.shape, dtype=complex)
        pts = np.exp(1j * w * ts_s) if ts_s is not None else 1j * w
        return np.asarray(self.wr_ss(ts_s)(pts)).reshape(-1)

    def with_tracking(self, tracking: TrackingSpec | None) -> Weights:
        """Return the same weights with another criterion (``None``: the thesis's)."""
        return replace(self, tracking=tracking)

    def W_matrix(self) -> NDArray[np.float64]:
        """Output weight ``W = diag(beta2, 1, 1)`` on ``[e_z, y, u]`` (Sec. 4.5.2)."""
        return np.diag([self.beta2, 1.0, 1.0])

    def V_matrix(self) -> NDArray[np.float64]:
        """Input weight ``V = diag(beta1, 1, 1)`` on ``[r_z, r_y, r_u]`` (Sec. 4.5.2)."""
        return np.diag([self.beta1, 1.0, 1.0])

    # ------------------------------------------------------------------ plant-dependent gain
    def for_plant(self, gy: control.LTI, bandwidth_hz: float = 60.0) -> Weights:
        """Return weights whose ``W1`` gain gives ``|W1 Gy| = 1`` at ``bandwidth_hz`` (Sec. 4.5.2).

        Parameters
        ----------
        gy : control.LTI
            Measured-output plant ``Gy`` (SISO, or the 2x1 ``[Gz; Gy]`` whose last output is used).
        bandwidth_hz : float
            Desired crossover of the shaped plant (thesis: 60 Hz).
        """
        if not isinstance(self.w1, LeadLagIntegrator):
            raise DataError("for_plant rescales a LeadLagIntegrator W1; scale a custom w1 yourself")
        f = as_positive_float(bandwidth_hz, "bandwidth_hz")
        sys = gy[gy.noutputs - 1, 0] if gy.noutputs > 1 else gy
        dt = getattr(sys, "dt", 0)
        pt = np.exp(1j * _w(f) * dt) if dt not in (0, None) else 1j * _w(f)
        mag_g = float(abs(np.asarray(sys(pt)).reshape(-1)[0]))
        if not np.isfinite(mag_g) or mag_g == 0:
            raise DataError(f"|Gy| at {f} Hz is {mag_g}; cannot set the W1 gain from it")
        return replace(self, w1=self.w1.with_gain_at(f, 1.0 / mag_g))
