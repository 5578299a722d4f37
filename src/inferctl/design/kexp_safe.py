"""A ``K_exp`` that is safe on an unknown plant (Sec. 4.5.2, made robust to unmodelled delay).

The thesis tuned ``K_exp`` by loop shaping on a measured FRF; a first FRF needs a
stabilizing controller.  The steps here, each a function:

1. :func:`pilot_gain_factor`: the pilot runs at the gain tuned on the engineer's model,
   lowered until that model *with an assumed extra delay* (the model has neither the ZOH
   nor the computational delay) keeps a minimum gain margin.
2. :func:`check_pilot`: the pilot record must stay bounded and periodic (its last two
   periods agree) before its FRF is used; otherwise the gain is lowered and the pilot rerun.
3. :func:`tune_on_frf`: on the pilot FRF, the gain is raised towards the crossover target
   only while the refined margins (:func:`refined_margins`) stay within :class:`KexpLimits`;
   when the delay eats the phase, the lead and roll-off corners are moved up.  When no
   candidate meets the limits, a :class:`~inferctl.errors.DataError` names the measured
   delay (:func:`estimate_delay_samples`) and the margins.

Frequencies in Hz in the options and results, rad/s inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.margins import Margins, margins_from_frd
from inferctl.design.weights import LeadLagIntegrator
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse

__all__ = [
    "KexpLimits",
    "KexpTuning",
    "PilotCheck",
    "check_pilot",
    "estimate_delay_samples",
    "margins_ok",
    "pilot_gain_factor",
    "refined_margins",
    "tune_on_frf",
]


@dataclass(frozen=True)
class KexpLimits:
    """Minimum margins of ``K_exp`` and the safety options of the pilot.

    The defaults admit the thesis's own ``K_exp`` (Table 4.1: 11 dB, 22.9 deg, 8.64 dB) and the
    default twin's (9.9 dB, 19.3 deg, 10.0 dB); 30 deg and 6 dB of peak sensitivity would
    reject both.

    Attributes
    ----------
    min_gain_margin_db : float
        Minimum gain margin (dB), default 6.
    min_phase_margin_deg : float
        Minimum phase margin (deg), default 15.
    max_sensitivity_db : float
        Maximum of ``|S|`` (the modulus margin as reported, dB), default 12.
    pilot_assumed_delay_samples : float
        Extra delay (samples) assumed on the engineer's model for the pilot gain, default 2
        (the ZOH's half sample, one computational sample and half a sample spare).
    pilot_min_gain_margin_db : float
        Gain margin (dB) the pilot needs on that delayed model, default 3.
    min_crossover_ratio : float
        Lowest crossover accepted, as a fraction of the target, default 0.4.
    pilot_max_abs_u : float
        Boundedness limit of the pilot's plant input (its unit, A), default 50.
    pilot_periodicity_tol : float
        Largest ``rms(y_last - y_previous) / rms(y_last)`` of a periodic pilot, default 0.2.
    max_pilot_attempts : int
        Pilot runs at most (each failed one halves the gain), default 4.
    """

    min_gain_margin_db: float = 6.0
    min_phase_margin_deg: float = 15.0
    max_sensitivity_db: float = 12.0
    pilot_assumed_delay_samples: float = 2.0
    pilot_min_gain_margin_db: float = 3.0
    min_crossover_ratio: float = 0.4
    pilot_max_abs_u: float = 50.0
    pilot_periodicity_tol: float = 0.2
    max_pilot_attempts: int = 4


@dataclass(frozen=True)
class PilotCheck:
    """Boundedness and periodicity of a pilot record (:func:`check_pilot`).

    Attributes
    ----------
    bounded : bool
        Every sample finite and ``max |u| <= pilot_max_abs_u``.
    periodic : bool
        The last two periods of ``y`` agree within ``pilot_periodicity_tol``.
    max_abs_u : float
        Largest ``|u|``.
    periodicity_ratio : float
        ``rms(y_last - y_previous) / rms(y_last)``.
    """

    bounded: bool
    periodic: bool
    max_abs_u: float
    periodicity_ratio: float

    @property
    def ok(self) -> bool:
        """Both checks passed."""
        return self.bounded and self.periodic


@dataclass(frozen=True, eq=False)
class KexpTuning:
    """Result of :func:`tune_on_frf`.

    Attributes
    ----------
    kexp : ExperimentalController
        The controller.
    margins : Margins
        Its refined margins on the pilot FRF.
    margins_at_target : Margins
        Refined margins of the original corners at the target crossover.
    gain_factor : float
        Gain relative to the one for the target crossover (1: target reached).
    corners_adapted : bool
        Whether the lead/roll-off corners were moved.
    """

    kexp: ExperimentalController
    margins: Margins
    margins_at_target: Margins
    gain_factor: float
    corners_adapted: bool


def _bary(z_s: NDArray, f_s: NDArray, z_t: NDArray, f_t: NDArray, z: NDArray) -> NDArray:
    """Barycentric rational through ``(z_s, f_s)``, weights fitted on ``(z_t, f_t)`` (Loewner)."""
    loew = (f_t[:, None] - f_s[None, :]) / (z_t[:, None] - z_s[None, :])
    w = np.linalg.svd(loew)[2][-1].conj()
    d = z[:, None] - z_s[None, :]
    exact = np.isclose(d, 0.0, atol=0.0)
    d[exact] = 1.0
    num = (w * f_s / d).sum(axis=1)
    den = (w / d).sum(axis=1)
    out = num / den
    hit = exact.any(axis=1)
    out[hit] = f_s[np.argmax(exact[hit], axis=1)]
    return np.asarray(out)


def refined_margins(omega_rad_s: NDArray[np.float64], L: NDArray[np.complex128], *,
                    half_window: int = 4, n_fine: int = 40) -> Margins:
    """Margins of a sampled loop, refined between grid points by local rational interpolation.

    Around every grid crossing of ``|L| = 1`` or of ``arg L = 180 deg`` and around the grid
    peak of ``|1/(1 + L)|``, ``2 half_window`` neighbours are interpolated by a barycentric
    rational function (alternate points as support, the others fix the weights through the
    Loewner matrix), which follows a lightly damped resonance between 1 Hz grid points; the
    margins are those of the grid with the interpolated points added.

    Parameters
    ----------
    omega_rad_s : ndarray
        Increasing positive frequencies (rad/s).
    L : ndarray
        Loop ``Gy K`` on the grid.
    half_window : int
        Half the number of grid points per local interpolant.
    n_fine : int
        Interpolated points per grid interval.

    Returns
    -------
    Margins
        Margins on the augmented grid (:func:`~inferctl.design.margins.margins_from_frd`).
    """
    om = np.asarray(omega_rad_s, float)
    lv = np.asarray(L, complex).reshape(-1)
    if om.shape != lv.shape or om.size < 2 * half_window + 1:
        raise ShapeError(f"omega_rad_s and L need equal lengths >= {2 * half_window + 1}")
    mag = np.abs(lv)
    ph = np.angle(-lv)
    idx: set[int] = {int(i) for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)}
    idx |= {int(i) for i in np.flatnonzero((np.diff(np.sign(ph)) != 0)
                                            & (np.abs(np.diff(ph)) < np.pi))}
    idx.add(int(np.argmax(1.0 / np.abs(1.0 + lv))))
    extra_w, extra_l = [om], [lv]
    for i in sorted(idx):
        lo, hi = max(0, i - half_window + 1), min(om.size, i + half_window + 1)
        if hi - lo < 4:
            continue
        zz, ff = 1j * om[lo:hi], lv[lo:hi]
        a, b = max(lo, i - 1), min(om.size - 1, i + 1)
        fine = np.linspace(om[a], om[b], 2 * n_fine + 1)[1:-1]
        vals = _bary(zz[0::2], ff[0::2], zz[1::2], ff[1::2], 1j * fine)
        good = np.isfinite(vals)
        extra_w.append(fine[good])
        extra_l.append(vals[good])
    w_all = np.concatenate(extra_w)
    l_all = np.concatenate(extra_l)
    order = np.argsort(w_all, kind="stable")
    w_all, l_all = w_all[order], l_all[order]
    keep = np.concatenate([[True], np.diff(w_all) > 1e-9 * w_all[1:]])
    with np.errstate(divide="ignore", invalid="ignore"):
        return margins_from_frd((w_all[keep], l_all[keep]))


def margins_ok(m: Margins, limits: KexpLimits) -> bool:
    """Whether margins meet the minima of :class:`KexpLimits`.

    Parameters
    ----------
    m : Margins
        Margins of a loop.
    limits : KexpLimits
        The minima.

    Returns
    -------
    bool
        Gain margin, phase margin and peak sensitivity all within the limits.
    """
    return bool(m.gain_margin_db >= limits.min_gain_margin_db
                and m.phase_margin_deg >= limits.min_phase_margin_deg
                and m.modulus_margin_db <= limits.max_sensitivity_db)


def _model_loop(gy_model: control.LTI, K: control.LTI, omega: NDArray, delay_s: float) -> NDArray:
    g = FrequencyResponse.from_system(gy_model, omega).data[:, 0, 0]
    k = FrequencyResponse.from_system(K, omega).data[:, 0, 0]
    return np.asarray(g * k * np.exp(-1j * omega * delay_s))


def pilot_gain_factor(gy_model: control.LTI, kexp_model: ExperimentalController,
                      limits: KexpLimits) -> tuple[float, Margins]:
    """Largest gain factor (1, 0.71, 0.5, ...) keeping the delayed model's gain margin.

    Parameters
    ----------
    gy_model : control.LTI
        The engineer's continuous model of ``Gy`` (no ZOH, no delay).
    kexp_model : ExperimentalController
        ``K_exp`` tuned on that model.
    limits : KexpLimits
        ``pilot_assumed_delay_samples`` and ``pilot_min_gain_margin_db``.

    Returns
    -------
    factor : float
        Gain factor for the pilot (at most 1, at least 1/32).
    margins : Margins
        Margins of the delayed model loop at that factor.
    """
    ts = kexp_model.ts_s
    om = 2 * np.pi * np.logspace(np.log10(0.5), np.log10(0.499 / ts), 4000)
    lv = _model_loop(gy_model, kexp_model.K_discrete, om, limits.pilot_assumed_delay_samples * ts)
    m = margins_from_frd((om, lv))
    factor = 1.0
    for _ in range(11):  # bounded: down to 2**-5
        if m.gain_margin_db >= limits.pilot_min_gain_margin_db and np.isfinite(m.phase_margin_deg):
            break
        factor /= np.sqrt(2.0)
        m = margins_from_frd((om, factor * lv))
    return float(factor), m


def check_pilot(u: NDArray[np.float64], y: NDArray[np.float64], period_samples: int,
                limits: KexpLimits) -> PilotCheck:
    """Boundedness and periodicity of a pilot record, checked before its FRF is used.

    Parameters
    ----------
    u, y : ndarray
        Plant input and measured output of the whole record.
    period_samples : int
        Samples per period of the excitation.
    limits : KexpLimits
        ``pilot_max_abs_u`` and ``pilot_periodicity_tol``.

    Returns
    -------
    PilotCheck
        The checks.
    """
    u = np.asarray(u, float)
    y = np.asarray(y, float)
    finite = bool(np.all(np.isfinite(u)) and np.all(np.isfinite(y)))
    max_u = float(np.max(np.abs(u))) if finite and u.size else float("inf")
    n = int(period_samples)
    if not finite or y.size < 2 * n:
        return PilotCheck(False, False, max_u, float("inf"))
    last, prev = y[-n:], y[-2 * n:-n]
    rms_last = float(np.sqrt(np.mean((last - last.mean()) ** 2)))
    ratio = float(np.sqrt(np.mean((last - prev) ** 2)) / rms_last) if rms_last > 0 else float("inf")
    return PilotCheck(max_u <= limits.pilot_max_abs_u, ratio <= limits.pilot_periodicity_tol,
                      max_u, ratio)


def estimate_delay_samples(gy: FrequencyResponse, gy_model: control.LTI, ts_s: float, *,
                           band_hz: tuple[float, float] = (12.0, 22.0)) -> float:
    """Delay of the measured ``Gy`` relative to a delay-free model, in samples.

    The slope of the unwrapped phase of ``Gy_measured / Gy_model`` over ``band_hz`` (between
    the suspension and the first flexible mode of the beam, 12-22 Hz: a band reaching the
    35 Hz mode gives -6.9 samples on the twin with E -20 %), by least squares.

    Parameters
    ----------
    gy : FrequencyResponse
        Measured SISO FRF.
    gy_model : control.LTI
        Model without delay and ZOH.
    ts_s : float
        Sampling time (s).
    band_hz : tuple of float
        Frequency band of the fit (Hz).

    Returns
    -------
    float
        The delay in samples (the ZOH contributes half a sample).
    """
    om = gy.omega_rad_s
    sel = (gy.freqs_hz >= band_hz[0]) & (gy.freqs_hz <= band_hz[1])
    if sel.sum() < 2:
        raise DataError(f"the FRF has fewer than 2 points in {band_hz} Hz; cannot estimate the delay")
    ratio = gy.data[sel, 0, 0] / FrequencyResponse.from_system(gy_model, om[sel]).data[:, 0, 0]
    ph = np.unwrap(np.angle(ratio))
    slope = np.polyfit(om[sel], ph, 1)[0]
    return float(-slope / ts_s)


def _loop_on_frf(gy: FrequencyResponse, par: LeadLagIntegrator, ts_s: float) -> NDArray[np.complex128]:
    k = FrequencyResponse.from_system(par.ss(ts_s), gy.omega_rad_s).data[:, 0, 0]
    return np.asarray(gy.data[:, 0, 0] * k)


def _candidates(params: LeadLagIntegrator, f_nyq_hz: float) -> list[LeadLagIntegrator]:
    out = [params.unit_gain()]
    for s in (1.5, 2.0, 3.0):
        fp, fr = params.fp_hz * s, params.fr_hz * s
        if fr < 0.9 * f_nyq_hz:
            out.append(LeadLagIntegrator(1.0, params.fz_hz, fp, params.fi_hz, fr))
    return out


def tune_on_frf(gy: FrequencyResponse, *, params: LeadLagIntegrator, crossover_hz: float,
                ts_s: float, limits: KexpLimits, delay_samples: float = float("nan")) -> KexpTuning:
    """Tune ``K_exp`` on a measured ``Gy``: target crossover only while the margins hold.

    For the given corners, then for lead/roll-off corners moved up by 1.5, 2 and 3 (phase
    lost to delay), the gain is lowered from the one giving ``crossover_hz`` in steps of
    0.5 dB until the refined margins meet ``limits``; the first candidate that reaches the
    target wins, else the one with the highest crossover above ``min_crossover_ratio``.

    Parameters
    ----------
    gy : FrequencyResponse
        Measured SISO FRF of ``Gy`` (discrete time base).
    params : LeadLagIntegrator
        Corner frequencies (gain ignored).
    crossover_hz : float
        Target crossover (Hz).
    ts_s : float
        Sampling time of ``K_exp``.
    limits : KexpLimits
        Minimum margins.
    delay_samples : float
        Measured delay, named in the error message.

    Returns
    -------
    KexpTuning
        Controller, margins and what was adapted.

    Raises
    ------
    DataError
        When no candidate meets the limits: names the delay and the margins at the target.
    """
    if gy.shape != (1, 1):
        raise ShapeError(f"Gy must be SISO, got shape {gy.shape}")
    om = gy.omega_rad_s
    keep = om > 0
    best: tuple[float, KexpTuning] | None = None
    m_target: Margins | None = None
    for ci, par in enumerate(_candidates(params, 0.5 / ts_s)):
        kx = design_kexp(gy, params=par, crossover_hz=crossover_hz, ts_s=ts_s)
        lv = _loop_on_frf(gy, par, ts_s)[keep] * kx.k
        for step in range(41):  # bounded: down to -20 dB
            g = 10 ** (-step / 40)
            m = refined_margins(om[keep], g * lv)
            if ci == 0 and step == 0:
                m_target = m
            if not np.isfinite(m.crossover_hz) or m.crossover_hz < limits.min_crossover_ratio * crossover_hz:
                break
            if margins_ok(m, limits):
                k_par = LeadLagIntegrator(kx.k * g, par.fz_hz, par.fp_hz, par.fi_hz, par.fr_hz)
                ctl = kx if step == 0 else ExperimentalController(
                    k_par, kx.k * g, k_par.ss(), k_par.ss(ts_s), float(m.crossover_hz),
                    crossover_hz, ts_s)
                res = KexpTuning(ctl, m, m_target if m_target is not None else m, g, ci > 0)
                if step == 0:
                    return res
                if best is None or m.crossover_hz > best[0]:
                    best = (float(m.crossover_hz), res)
                break
    if best is not None:
        return best[1]
    mt = m_target
    raise DataError(
        f"no K_exp meets the margin minima (gain >= {limits.min_gain_margin_db} dB, phase >= "
        f"{limits.min_phase_margin_deg} deg, max |S| <= {limits.max_sensitivity_db} dB) with a "
        f"crossover above {limits.min_crossover_ratio * crossover_hz:.3g} Hz: the pilot FRF shows a "
        f"delay of {delay_samples:.2f} samples beyond the model, and at the {crossover_hz} Hz target "
        f"the margins are {mt.gain_margin_db:.2f} dB, {mt.phase_margin_deg:.1f} deg, max |S| "
        f"{mt.modulus_margin_db:.2f} dB" if mt is not None else "no K_exp meets the margin minima")
