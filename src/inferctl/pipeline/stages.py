"""Plant and experiment steps of the pipeline (thesis Ch. 2, Sec. 2.2, 4.5.2).

Functions from the configuration and upstream results to frozen result objects; the stage
modules (``stage_*.py``) wire them into the graph of :mod:`inferctl.pipeline.graph`.
Frequencies in the configuration are in Hz; the functions convert to rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.loop_controller import InLoopController, excitation_gain_of
from inferctl.experiment.bla import BestLinearApproximation
from inferctl.experiment.datasets import MultisineSpec
from inferctl.experiment.frf import ClosedLoopFRF
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import Plant
from inferctl.experiment.schedule import (
    ExperimentConfig,
    ExperimentSchedule,
    experiment_schedule,
    run_group,
    stream_seed,
)
from inferctl.experiment.shaping import ShapedMultisine
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import ExperimentSection, TwinSection
from inferctl.plant.fem import engineer_model, engineer_modes_hz
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.plant.twin_config import twin_params_from_mapping

__all__: list[str] = []

def seed_for(cfg: RunConfig, stream: str) -> int:
    """Seed of one random stream of the run (:func:`~inferctl.experiment.schedule.stream_seed`).

    Parameters
    ----------
    cfg : RunConfig
        The configuration (its master seed).
    stream : str
        One of :data:`~inferctl.experiment.schedule.STREAMS`, or the name of a new stream.

    Returns
    -------
    int
        The seed.
    """
    return stream_seed(cfg.seed, stream)


def experiment_schedule_of(cfg: RunConfig, ts_s: float,
                           kexp: InLoopController | None = None) -> ExperimentSchedule:
    """Return the run's experiment schedule (:func:`~inferctl.experiment.schedule.experiment_schedule`).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]``, ``[validation] n_periods`` and the seed.
    ts_s : float
        Sampling time of the plant (s).
    kexp : ExperimentalController or LoopController, optional
        The controller in the loop: a :class:`~inferctl.design.loop_controller.LoopController`
        with an ``excitation_gain`` scales every experiment but the pilot (issue 21).

    Returns
    -------
    ExperimentSchedule
        Every planned experiment.
    """
    return experiment_schedule(ExperimentConfig.from_config(cfg.data), ts_s,
                               gain=excitation_gain_of(kexp))


# ----------------------------------------------------------------------------- plant (Ch. 2)
def twin_params(cfg: RunConfig) -> TwinParams:
    """Twin parameters from the ``[twin]`` section (defaults: :class:`TwinParams`).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[twin]``: ``noise``, ``nonlinearity`` and ``params`` (every field of
        :class:`TwinParams`, ``material`` and ``geometry`` as sub-tables; checked by
        :func:`~inferctl.plant.twin_config.twin_params_from_mapping`, documented by
        :func:`~inferctl.plant.twin_config.twin_param_docs`).

    Returns
    -------
    TwinParams
        The parameters.

    Raises
    ------
    DataError
        For an unknown key, a wrong type, a value out of range or a list of the wrong length
        (the message names the key).
    """
    sec = TwinSection.of(cfg)
    p = twin_params_from_mapping(dict(sec.params))
    if not sec.noise:
        p = replace(p, quantization_m=0.0, noise_std_m=0.0, drift_std_m=0.0)
    if not sec.nonlinearity:
        p = replace(p, bracket_k3_n_m3=0.0)
    return p


def build_twin(cfg: RunConfig) -> DigitalTwin:
    """Build the digital twin (SPEC stage 1).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[twin]``.

    Returns
    -------
    DigitalTwin
        The twin.
    """
    return DigitalTwin.build(twin_params(cfg))


@dataclass(frozen=True, eq=False)
class EngineerModel:
    """The engineer's first-principles FEM model (Sec. 2.3, Fig. 2.5): continuous ``u -> [z, y]``.

    Attributes
    ----------
    sys : control.StateSpace
        Continuous-time model ``u -> [z, y]``.
    modes_hz : ndarray
        Its eigenfrequencies (Hz).
    """

    sys: control.StateSpace
    modes_hz: NDArray[np.float64]


def engineer_model_stage(cfg: RunConfig) -> EngineerModel:
    """Engineer's FEM model with the thesis's data (symmetric, no delay, few modes).

    Parameters
    ----------
    cfg : RunConfig
        Unused (the model has no options).

    Returns
    -------
    EngineerModel
        The model and its modes.
    """
    return EngineerModel(engineer_model(), engineer_modes_hz())


# ----------------------------------------------------------------------------- experiments
def multisine_spec(cfg: RunConfig, ts_s: float) -> MultisineSpec:
    """Multisine specification of the ``[experiment]`` section (Sec. 2.2.3).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]``.
    ts_s : float
        Sampling time (s) of the plant.

    Returns
    -------
    MultisineSpec
        The design parameters.
    """
    return ExperimentConfig.from_config(cfg.data).spec(ts_s)


@dataclass(frozen=True)
class FrfAccuracy:
    """Accuracy of the estimated plant FRF against the twin's exact FRF (``frf.*`` in results).

    Attributes
    ----------
    max_rel_error_vs_truth : float
        Maximum over the grid up to ``f_max_hz`` of ``|G_est - G_true| / |G_true|`` for Gy and
        Gz, on the frequencies where the estimated relative standard deviation is below
        ``rel_std_limit``.
    max_rel_error_gy, max_rel_error_gz : float
        The same per output.
    median_rel_error : float
        Median over both outputs.
    max_abs_z_score : float
        Largest ``|G_est - G_true| / std``.
    f_max_hz, rel_std_limit : float
        The limits used.
    n_freqs_used, n_freqs : int
        Frequencies used, and frequencies up to ``f_max_hz``.
    """

    max_rel_error_vs_truth: float
    max_rel_error_gy: float
    max_rel_error_gz: float
    median_rel_error: float
    max_abs_z_score: float
    f_max_hz: float
    rel_std_limit: float
    n_freqs_used: int
    n_freqs: int


@dataclass(frozen=True, eq=False)
class IdentificationExperiment:
    """The identification experiment with ``K_exp`` (Sec. 2.2.3, 4.5.3) and its FRFs.

    Attributes
    ----------
    frf : ClosedLoopFRF
        Closed-loop FRFs ``[Gz S, Gy S, S]`` and plant FRF with covariance.
    multisine : Multisine
        The excitation.
    truth : FrequencyResponse or None
        The twin's exact linear FRF on the same grid (the thesis never had it); ``None`` for
        a plant without truth.
    excerpt : dict
        First two periods of the record (for plots): ``t_s, r_u, u, y, z``.
    snr_y_db, snr_z_db : float
        Output SNR of the raw record (signal power over noise power, one period), in dB.
    n_periods : int
        Periods applied.
    accuracy : FrfAccuracy or None
        The estimate against the truth (:func:`frf_accuracy`); ``None`` without truth.
    fem_frf : FrequencyResponse or None
        The engineer's FEM model on the same grid (Fig. 2.5), when it was given.
    bla : BestLinearApproximation or None
        The BLA of the realizations with its noise and total variances (``None`` for one
        realization).
    shaped : ShapedMultisine or None
        The amplitude shaping of the excitation, when the detection stage shaped it.
    """

    frf: ClosedLoopFRF
    multisine: Multisine
    truth: FrequencyResponse | None
    excerpt: dict[str, NDArray[np.float64]]
    snr_y_db: float
    snr_z_db: float
    n_periods: int
    accuracy: FrfAccuracy | None
    fem_frf: FrequencyResponse | None = None
    bla: BestLinearApproximation | None = None
    shaped: ShapedMultisine | None = None


def identification_experiment(cfg: RunConfig, plant: Plant, kexp: InLoopController, *,
                              fem: EngineerModel | None = None,
                              shaped: ShapedMultisine | None = None,
                              progress: Any = None) -> IdentificationExperiment:
    """Run the closed-loop identification experiment with ``K_exp`` and estimate the FRFs.

    The identification entries of the schedule (:mod:`inferctl.experiment.schedule`):
    ``[experiment] duration_s`` is split into ``n_realizations`` random-phase realizations of
    the multisine (one: the thesis's experiment of Sec. 2.2.3), averaged to the BLA
    (:func:`~inferctl.experiment.schedule.run_group`); with ``shaped`` the lines the
    detection found distorted have the lower amplitudes of
    :func:`~inferctl.experiment.shaping.shape_multisine`.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]`` and the seed.
    plant : Plant
        The plant: its exact FRF (``plant.truth``) is compared when it has one.
    kexp : ExperimentalController or LoopController
        The controller in the loop.
    fem : EngineerModel, optional
        Evaluated on the FRF grid for comparison (Fig. 2.5).
    shaped : ShapedMultisine, optional
        The shaped excitation from the detection stage (default: the configured multisine).
    progress : callable, optional
        ``progress(message, fraction_done)`` of :func:`~inferctl.experiment.run_experiment`.

    Returns
    -------
    IdentificationExperiment
        FRFs, BLA, truth (``None`` without one), SNR and accuracy.
    """
    ex = ExperimentSection.of(cfg)
    entries = experiment_schedule_of(cfg, plant.ts_s, kexp).group("identification")
    base = None if shaped is None else shaped.multisine
    ms = entries[0].excitation(base)
    n_periods = round(ex.duration_s / ex.period_s)
    n_tr = entries[0].n_transient
    meas = run_group(plant, kexp.K_discrete, entries, shaped=base, progress=progress)
    rec = meas.results[0].record
    n2 = 2 * ms.period_samples
    excerpt = {"t_s": np.asarray(np.arange(n2) * rec.ts_s, dtype=float), "r_u": rec.r_u[:n2],
               "u": rec.u[:n2], "y": rec.y[:n2], "z": rec.z[:n2]}
    snr = _record_snr_db(rec, ms.period_samples, n_tr)
    frf = meas.frf
    om = frf.omega_rad_s
    truth = None if plant.truth is None else plant.truth.frf(om)
    acc = (frf_accuracy(frf.plant, truth, f_max_hz=ex.frf_error_f_max_hz)
           if truth is not None else None)
    fem_frf = None if fem is None else FrequencyResponse.from_system(fem.sys, om)
    return IdentificationExperiment(frf, ms, truth, excerpt, snr["y"], snr["z"], n_periods,
                                    acc, fem_frf, meas.bla, shaped)


def _record_snr_db(rec: Any, n_per: int, n_tr: int) -> dict[str, float]:
    """Output SNR in dB: power of the period-averaged signal over the power of the residual noise."""
    out = {}
    for name in ("y", "z"):
        x = np.asarray(getattr(rec, name))
        m = x.size // n_per
        periods = x[n_tr * n_per : m * n_per].reshape(-1, n_per)
        mean = periods.mean(axis=0)
        noise = periods - mean
        p_sig = float(np.mean((mean - mean.mean()) ** 2))
        p_noise = float(np.mean(noise**2)) * periods.shape[0] / max(periods.shape[0] - 1, 1)
        out[name] = 10 * np.log10(p_sig / p_noise) if p_noise > 0 else float("inf")
    return out


def frf_accuracy(est: FrequencyResponse, truth: FrequencyResponse, *, f_max_hz: float,
                 rel_std_limit: float = 0.1) -> FrfAccuracy:
    """Compare an estimated plant FRF ``[Gz; Gy]`` with the exact one.

    Parameters
    ----------
    est : FrequencyResponse
        Estimate with covariance (outputs ``z, y``).
    truth : FrequencyResponse
        Exact FRF on the same grid.
    f_max_hz : float
        Upper frequency of the comparison (Hz).
    rel_std_limit : float
        Frequencies whose estimated relative std exceeds this are not used.

    Returns
    -------
    FrfAccuracy
        Error figures.
    """
    f = est.freqs_hz
    errs, zs, used = [], [], np.ones(f.size, bool) & (f <= f_max_hz)
    std = est.std()
    for k, name in enumerate(("z", "y")):
        g = est.response(name, 0)
        t = truth.response(name, 0)
        rel_std = std[:, k, 0] / np.abs(g)
        used &= rel_std < rel_std_limit
        errs.append(np.abs(g - t) / np.abs(t))
        zs.append(np.abs(g - t) / np.maximum(std[:, k, 0], 1e-300))
    ez, ey = (e[used] for e in errs)
    return FrfAccuracy(
        max_rel_error_vs_truth=float(max(ez.max(), ey.max())),
        max_rel_error_gy=float(ey.max()),
        max_rel_error_gz=float(ez.max()),
        median_rel_error=float(np.median(np.concatenate([ez, ey]))),
        max_abs_z_score=float(max(zs[0][used].max(), zs[1][used].max())),
        f_max_hz=f_max_hz,
        rel_std_limit=rel_std_limit,
        n_freqs_used=int(used.sum()),
        n_freqs=int((f <= f_max_hz).sum()),
    )


def truth_grid_rad_s(fs_hz: float, n: int = 2000) -> NDArray[np.float64]:
    """Dense log grid 0.5 Hz .. 0.999 Nyquist for criteria on the twin's exact FRF.

    Parameters
    ----------
    fs_hz : float
        Sampling frequency of the plant (Hz; it sets the upper end).
    n : int
        Number of points.

    Returns
    -------
    ndarray
        Frequencies in rad/s.
    """
    return 2 * np.pi * np.logspace(np.log10(0.5), np.log10(0.999 * fs_hz / 2), n)
