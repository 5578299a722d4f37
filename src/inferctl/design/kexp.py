"""The experimental controller ``K_exp`` of Sec. 4.5.2 (eq. 4.19, corrected; Table 4.1).

``K_exp = k (s/wz + 1)/(s/wp + 1) * (s/wi + 1)/s * 1/(s/wr + 1)`` with
``fz = 3.67 Hz, fp = 77 Hz, fi = 2.75 Hz, fr = 121 Hz`` (the printed eq. (4.19) swaps the
integrator-zero and roll-off factors; see :mod:`inferctl.design.weights`).  The gain ``k``
puts the first crossover ``|Gy K_exp| = 1`` at 11 Hz.  It is computed from a measured FRF of
``Gy`` (interpolated in log-magnitude over log-frequency between grid points when 11 Hz is
not a grid point) or from a model of ``Gy``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import control
import numpy as np

from inferctl._checks import as_positive_float
from inferctl.design.margins import margins_from_frd, margins_from_model
from inferctl.design.weights import LeadLagIntegrator
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["KEXP_PARAMS", "ExperimentalController", "design_kexp", "gy_magnitude_at"]

#: Corner frequencies of ``K_exp`` (Sec. 4.5.2), unit gain.
KEXP_PARAMS = LeadLagIntegrator(gain=1.0, fz_hz=3.67, fp_hz=77.0, fi_hz=2.75, fr_hz=121.0)


@dataclass(frozen=True, eq=False)
class ExperimentalController:
    """Result of :func:`design_kexp`.

    Attributes
    ----------
    params : LeadLagIntegrator
        The controller with the computed gain (``params.gain == k``).
    k : float
        Gain (A/m if ``Gy`` is in m/A).
    K_continuous : control.StateSpace
        Continuous-time controller.
    K_discrete : control.StateSpace
        Tustin discretization at ``ts_s`` (no prewarping).
    crossover_hz : float
        The first gain crossover of ``|Gy K|`` actually obtained (= the target unless the
        loop has a dip below 1 at a lower frequency; then the lower crossing is reported).
    target_crossover_hz : float
        The requested crossover (11 Hz in the thesis).
    ts_s : float
        Sampling time of ``K_discrete``.
    """

    params: LeadLagIntegrator
    k: float
    K_continuous: control.StateSpace
    K_discrete: control.StateSpace
    crossover_hz: float
    target_crossover_hz: float
    ts_s: float


def gy_magnitude_at(gy: FrequencyResponse | control.LTI, f_hz: float) -> float:
    """``|Gy(j 2 pi f_hz)|`` from a model, or from an FRF interpolated in log-magnitude.

    For data the interpolation is linear in ``log|Gy|`` versus ``log f`` between the two
    grid points around ``f_hz``; ``f_hz`` must lie inside the grid.

    Parameters
    ----------
    gy : FrequencyResponse or control.LTI
        SISO FRF or model of ``Gy``.
    f_hz : float
        Frequency (Hz).

    Returns
    -------
    float
        The magnitude.

    Raises
    ------
    ShapeError
        If ``gy`` is not SISO.
    DataError
        If ``f_hz`` lies outside the FRF's grid.
    """
    f = as_positive_float(f_hz, "f_hz")
    w = 2 * np.pi * f
    if isinstance(gy, FrequencyResponse):
        if gy.shape != (1, 1):
            raise ShapeError(f"Gy must be SISO, got shape {gy.shape}; select it with frf['y', 'u']")
        om = gy.omega_rad_s
        if not (om[0] <= w <= om[-1]) or om[0] <= 0:
            raise DataError(
                f"{f} Hz lies outside the FRF grid {gy.freqs_hz[0]:.4g}..{gy.freqs_hz[-1]:.4g} Hz"
            )
        mag = np.abs(gy.data[:, 0, 0])
        return float(np.exp(np.interp(np.log(w), np.log(om), np.log(mag))))
    if (gy.noutputs, gy.ninputs) != (1, 1):
        raise ShapeError(f"Gy must be SISO, got {gy.noutputs}x{gy.ninputs}")
    tb = timebase_of(gy)
    return float(abs(np.asarray(gy(tb.point(w))).reshape(-1)[0]))


def design_kexp(
    gy: FrequencyResponse | control.LTI,
    *,
    params: LeadLagIntegrator = KEXP_PARAMS,
    crossover_hz: float = 11.0,
    ts_s: float = 1e-3,
) -> ExperimentalController:
    """Design ``K_exp`` (eq. 4.19 corrected) with its first crossover at ``crossover_hz``.

    Parameters
    ----------
    gy : FrequencyResponse or control.LTI
        Measured FRF of ``Gy`` (SISO) or a model of it.
    params : LeadLagIntegrator
        Corner frequencies (the gain is ignored); default :data:`KEXP_PARAMS`.
    crossover_hz : float
        Target crossover (Hz); ``k = 1/|Gy(j w_c) C_1(j w_c)|`` with ``C_1`` the unit-gain filter.
    ts_s : float
        Sampling time of the Tustin discretization.

    Returns
    -------
    ExperimentalController
        The controller, continuous and discrete, and the crossover obtained.

    Examples
    --------
    >>> import control
    >>> gy = control.tf([1.0], [1.0, 0.0, 0.0])          # a rigid body, 1/s^2
    >>> K = design_kexp(gy, crossover_hz=11.0, ts_s=1e-3)
    >>> round(K.crossover_hz, 3), K.K_discrete.dt
    (11.0, 0.001)
    """
    fc = as_positive_float(crossover_hz, "crossover_hz")
    ts = as_positive_float(ts_s, "ts_s")
    unit = params.unit_gain()
    wc = 2 * np.pi * fc
    mag_g = gy_magnitude_at(gy, fc)
    if isinstance(gy, FrequencyResponse) and isinstance(gy.timebase, Discrete):
        mag_c = float(abs(np.asarray(unit.tf(gy.timebase.ts_s)(gy.timebase.point(wc))).reshape(-1)[0]))
    elif not isinstance(gy, FrequencyResponse) and isinstance(timebase_of(gy), Discrete):
        tb = cast(Discrete, timebase_of(gy))  # Discrete by the elif condition
        mag_c = float(abs(np.asarray(unit.tf(tb.ts_s)(tb.point(wc))).reshape(-1)[0]))
    else:
        mag_c = float(abs(unit.freqresp(wc)))
    if not np.isfinite(mag_g) or mag_g <= 0:
        raise DataError(f"|Gy| at {fc} Hz is {mag_g}; cannot set the K_exp gain")
    k = 1.0 / (mag_g * mag_c)
    par = LeadLagIntegrator(k, params.fz_hz, params.fp_hz, params.fi_hz, params.fr_hz)
    Kc = par.ss()
    Kd = par.ss(ts)
    # the crossover actually obtained (first crossing of |L| = 1)
    if isinstance(gy, FrequencyResponse):
        Kgrid = Kd if isinstance(gy.timebase, Discrete) else Kc
        pts = np.array([gy.timebase.point(w) for w in gy.omega_rad_s])
        kd = np.asarray(Kgrid(pts)).reshape(-1)
        lv = gy.data[:, 0, 0] * kd
        keep = gy.omega_rad_s > 0
        got = margins_from_frd((gy.omega_rad_s[keep], lv[keep])).crossover_hz
    else:
        Kl = Kd if isinstance(timebase_of(gy), Discrete) else Kc
        got = margins_from_model(control.series(Kl, gy)).crossover_hz
    return ExperimentalController(par, float(k), Kc, Kd, float(got), fc, ts)
