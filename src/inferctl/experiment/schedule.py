"""The experiment schedule: every experiment of the method, from the configuration (Sec. 2.2.3, 4.5.2, 6.2.2).

:func:`experiment_schedule` is a pure function of the experiment configuration
(:class:`ExperimentConfig`, the ``[experiment]`` section, the validation periods and the master
seed) and the sampling time.  It yields one :class:`PlannedExperiment` per record: the pilot of
``K_exp`` (Sec. 4.5.2), the detection realizations of the nonlinear distortion (BLA), the
identification realizations (Sec. 2.2.3, 4.5.3) and the validation data sets of Sec. 6.2.2,
each with its multisine, periods, transient periods, realization, random streams and record
name.  The pipeline's stages run its entries on any plant (:func:`run_planned`,
:func:`run_group`), ``inferctl plan`` writes them for a real setup, and the configuration
checks count periods with :func:`periods_per_realization`.  Frequencies in Hz.

The random streams of a run are named once, in :data:`STREAMS`; :func:`stream_seed` derives
each from the master seed.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from inferctl.errors import DataError
from inferctl.experiment.datasets import (
    DENSE_NAME,
    DenseGrid,
    ExperimentResult,
    MultisineSpec,
    experiment_seeds,
    run_experiment,
    validation_experiments,
)
from inferctl.experiment.frf import Periodicity
from inferctl.experiment.loop_gain import ExcitationGain
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import Plant
from inferctl.experiment.shaping import Realizations, realization_multisines, run_realizations

__all__ = ["LOW_AMPLITUDE_NAME", "PILOT_PERIODS", "STREAMS", "VALIDATION_SETS", "ExperimentConfig",
           "ExperimentSchedule", "PlannedExperiment", "ValidationSet", "experiment_schedule",
           "periods_per_realization",
           "run_group", "run_planned", "stream_seed"]

#: The independent random streams of a run (phases and noise of each experiment, the noise of
#: the step runs), each seeded from the master seed by :func:`stream_seed`.
STREAMS: tuple[str, ...] = ("pilot_phases", "pilot_noise", "id_phases", "id_noise", "step_noise",
                            "bla_phases", "bla_noise", "id_realizations", "validation")
#: Offsets of the first streams (the others': derived from the name).
_OFFSETS = {"pilot_phases": 1, "pilot_noise": 2, "id_phases": 3, "id_noise": 4, "step_noise": 5}
#: Periods of the pilot experiment of ``K_exp`` (Sec. 4.5.2).
PILOT_PERIODS = 24
#: Record name of the low-amplitude validation data set (``[validation] low_amplitude``).
LOW_AMPLITUDE_NAME = "low_amplitude"


def stream_seed(seed: int, stream: str) -> int:
    """Seed of one random stream of a run, derived from the master seed.

    Parameters
    ----------
    seed : int
        The master seed.
    stream : str
        One of :data:`STREAMS`, or the name of a new stream: its offset is derived from the
        name (CRC-32), so adding a stream changes no other stream.

    Returns
    -------
    int
        A seed independent of the other streams' (``numpy.random.SeedSequence``).

    Raises
    ------
    DataError
        If ``stream`` is not an identifier.

    Examples
    --------
    >>> stream_seed(2010, "pilot_noise") == stream_seed(2010, "pilot_noise") != stream_seed(2010, "id_noise")
    True
    """
    if not stream or not stream.isidentifier():
        raise DataError(f"a random stream needs an identifier as its name, got {stream!r}")
    offset = _OFFSETS.get(stream, 1000 + zlib.crc32(stream.encode("ascii", "replace")))
    return int(np.random.SeedSequence([seed, offset]).generate_state(1)[0])


def periods_per_realization(duration_s: float, period_s: float, n_realizations: int) -> int:
    """Periods of one realization when ``duration_s`` is split into ``n_realizations``.

    Parameters
    ----------
    duration_s, period_s : float
        Total duration and period (s).
    n_realizations : int
        Realizations (at least one is counted).

    Returns
    -------
    int
        ``round(duration_s / period_s) // n_realizations`` (transient periods included).

    Examples
    --------
    >>> periods_per_realization(1200.0, 1.0, 8)
    150
    """
    return round(duration_s / period_s) // max(int(n_realizations), 1)


@dataclass(frozen=True)
class ExperimentConfig:
    """What the schedule depends on: the ``[experiment]`` section, the validation periods, the seed.

    Attributes
    ----------
    seed : int
        Master seed of the run.
    period_s : float
        Multisine period (s).
    f_min_hz, f_max_hz : float
        Excited band (Hz).
    rms_a : float
        RMS of the excitation ``r_u`` (A).
    phases : str
        Phase choice of the multisines (thesis: ``"random"``).
    duration_s : float
        Duration of the identification experiment, all realizations (s).
    detection_duration_s : float
        Duration of the distortion detection, all realizations (s; 0: none).
    n_realizations : int
        Random-phase realizations of the identification (and detection) experiment.
    n_transient_periods : int
        Transient periods dropped per experiment.
    validation_periods : int
        Periods of each validation experiment (``[validation] n_periods``, of the
        identification period; without a ``[validation]`` section, e.g. for a stage that
        does not declare it and runs no validation entry, the identification periods).
    dense_period_s : float
        Period of the dense fifth data set (s; ``[validation] dense_period_s``, 0: none;
        :class:`~inferctl.experiment.datasets.DenseGrid`, issue 16 item 4).
    dense_f_max_hz : float
        Its highest line (Hz; ``[validation] dense_f_max_hz``).
    low_amplitude : float
        Amplitude of the low-amplitude data set relative to the identification input
        (``[validation] low_amplitude``, 0: none; :data:`LOW_AMPLITUDE_NAME`).
    """

    seed: int
    period_s: float
    f_min_hz: float
    f_max_hz: float
    rms_a: float
    phases: str
    duration_s: float
    detection_duration_s: float
    n_realizations: int
    n_transient_periods: int
    validation_periods: int
    dense_period_s: float = 0.0
    dense_f_max_hz: float = 30.0
    low_amplitude: float = 0.0

    @classmethod
    def from_config(cls, data: Mapping[str, Any]) -> ExperimentConfig:
        """Read the configuration dict (``seed``, ``[experiment]``, ``[validation] n_periods``).

        Parameters
        ----------
        data : Mapping
            The run's configuration data.

        Returns
        -------
        ExperimentConfig
            The typed section.
        """
        ex = data["experiment"]
        val = data.get("validation", {})
        return cls(int(data["seed"]), float(ex["period_s"]), float(ex["f_min_hz"]),
                   float(ex["f_max_hz"]), float(ex["rms_a"]), str(ex["phases"]),
                   float(ex["duration_s"]), float(ex["detection_duration_s"]),
                   int(ex["n_realizations"]), int(ex["n_transient_periods"]),
                   int(val.get("n_periods", round(ex["duration_s"] / ex["period_s"]))),
                   float(val.get("dense_period_s", 0.0)), float(val.get("dense_f_max_hz", 30.0)),
                   float(val.get("low_amplitude", 0.0)))

    def spec(self, ts_s: float) -> MultisineSpec:
        """Return the multisine design at the plant's sampling time ``ts_s`` (s)."""
        return MultisineSpec(ts_s=ts_s, period_s=self.period_s, f_min_hz=self.f_min_hz,
                             f_max_hz=self.f_max_hz, rms=self.rms_a, phases=self.phases)  # type: ignore[arg-type]

    def seed_of(self, stream: str) -> int:
        """Return the seed of a random stream (:func:`stream_seed`)."""
        return stream_seed(self.seed, stream)

    @property
    def detection_periods(self) -> int:
        """Periods per detection realization (0: no detection, or one realization)."""
        if self.n_realizations <= 1:
            return 0
        return periods_per_realization(self.detection_duration_s, self.period_s, self.n_realizations)

    @property
    def identification_periods(self) -> int:
        """Periods per identification realization (transient included)."""
        return periods_per_realization(self.duration_s, self.period_s, self.n_realizations)


@dataclass(frozen=True, eq=False)
class PlannedExperiment:
    """One planned closed-loop experiment on ``r_u`` with ``K_exp`` (one record).

    Attributes
    ----------
    name : str
        Record name (``pilot``, ``detection_1``, ``identification``, ``new_noise``, ...).
    group : str
        ``"pilot"``, ``"detection"``, ``"identification"`` or ``"validation"``.
    purpose : str
        One sentence for the plan's manifest.
    base : Multisine
        Realization 0 of the group's excitation before any shaping.
    realization, n_realizations : int
        Index of this realization and realizations in the group (realization ``m >= 1`` has
        the lines and amplitudes of realization 0 and new phases).
    phase_seed : int
        Seed of the phases of realizations ``1 .. M-1``.
    n_periods, n_transient : int
        Periods applied and dropped (of this experiment's own period).
    noise_seed : int
        Noise seed passed to the plant.
    streams : tuple of str
        The random streams its phases and noise come from.
    shaped : bool
        The excitation is the identification input lowered on the distorted lines, known only
        once the detection has run (:meth:`excitation` needs it).
    amplitude : float
        Factor on the excitation's amplitudes (1; the low-amplitude data set: below 1).
    """

    name: str
    group: str
    purpose: str
    base: Multisine
    realization: int
    n_realizations: int
    phase_seed: int
    n_periods: int
    n_transient: int
    noise_seed: int
    streams: tuple[str, ...]
    shaped: bool = False
    amplitude: float = 1.0

    def excitation(self, shaped: Multisine | None = None) -> Multisine:
        """Return the excitation of this experiment.

        Parameters
        ----------
        shaped : Multisine, optional
            The shaped identification excitation (from the detection), for ``shaped`` entries.

        Returns
        -------
        Multisine
            The multisine of this realization.

        Raises
        ------
        DataError
            For a shaped entry without the shaped excitation.
        """
        base = self.base
        if self.shaped:
            if shaped is None:
                raise DataError(f"experiment {self.name!r} needs the shaped excitation of the "
                                "detection; run the detection experiments first")
            base = shaped
        if self.realization > 0:
            base = realization_multisines(base, self.n_realizations, self.phase_seed)[self.realization]
        return base if self.amplitude == 1.0 else base.scaled(self.amplitude)


@dataclass(frozen=True)
class ValidationSet:
    """A validation data set of Sec. 6.2.2 run after the identification experiment.

    Attributes
    ----------
    name : str
        Record name.
    purpose : str
        One sentence for the manifest.
    same_input : bool
        Repeat the identification input (only the noise is new).
    period_factor : int
        Period (and line spacing) in multiples of the identification period.
    offset : bool
        Shift the lines by half the identification line spacing (between its lines).
    dense : DenseGrid or None
        Instead, every harmonic of ``1 / dense.period_s`` up to ``dense.f_max_hz``
        (:func:`~inferctl.experiment.datasets.validation_experiments`, issue 16 item 4).
    amplitude : float
        Factor on the excitation's amplitudes (1, or below 1 for the low-amplitude set).
    """

    name: str
    purpose: str
    same_input: bool = False
    period_factor: int = 1
    offset: bool = False
    dense: DenseGrid | None = None
    amplitude: float = 1.0


#: The validation data sets (the identification experiment is the first, Sec. 6.2.2).
VALIDATION_SETS: tuple[ValidationSet, ...] = (
    ValidationSet("new_noise", "validation: same input, new noise (Sec. 6.2.2)", same_input=True),
    ValidationSet("new_phases", "validation: same lines, new random phases (Sec. 6.2.2)"),
    ValidationSet("offset_grid", "validation: lines between the identification lines, 2x period "
                  "(Sec. 6.2.2)", period_factor=2, offset=True),
)


@dataclass(frozen=True, eq=False)
class ExperimentSchedule:
    """Every planned experiment of a run, in the order they are made.

    Attributes
    ----------
    entries : tuple of PlannedExperiment
        Pilot, detection realizations, identification realizations, validation data sets.
    """

    entries: tuple[PlannedExperiment, ...]

    def group(self, name: str) -> tuple[PlannedExperiment, ...]:
        """Return the entries of one group (``pilot``, ``detection``, ...), in order."""
        return tuple(e for e in self.entries if e.group == name)

    def entry(self, name: str) -> PlannedExperiment:
        """Return the entry of the record ``name``.

        Raises
        ------
        KeyError
            For an unknown name.
        """
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(f"no planned experiment {name!r}; planned: {[e.name for e in self.entries]}")


def _names(base: str, n: int) -> list[str]:
    """Return ``[base]`` for one realization, else ``[base_1, ..., base_n]``."""
    return [base] if n == 1 else [f"{base}_{m}" for m in range(1, n + 1)]


def _validation_entry(v: ValidationSet, cfg: ExperimentConfig, spec: MultisineSpec,
                      ident: Multisine, shaped: bool) -> PlannedExperiment:
    """Return the entry of a validation data set (seeds of :func:`experiment_seeds`)."""
    seeds = experiment_seeds(cfg.seed_of("validation"))
    phase = seeds.get(f"{v.name}.phase", cfg.seed_of(f"{v.name}_phases"))
    noise = seeds.get(f"{v.name}.noise", cfg.seed_of(f"{v.name}_noise"))
    k = int(v.period_factor)
    if v.same_input:
        ms = ident
    elif v.dense is not None:  # the library's design of the dense set (one source)
        ms = validation_experiments(spec, cfg.seed_of("validation"), identification=ident,
                                    dense=v.dense)[v.name]
    elif k == 1 and not v.offset:
        ms = spec.design(phase, phases="random")
    else:  # a longer period: lines at the identification spacing, or between them
        extra: dict[str, Any] = {"grid_offset_hz": spec.harmonic_step / spec.period_s / 2} if v.offset else {}
        ms = spec.design(phase, period_s=k * spec.period_s, harmonic_step=k * spec.harmonic_step,
                         phases="random", **extra)
    ratio = max(1, int(v.period_factor))
    n_tr = -(-cfg.n_transient_periods // ratio)
    n_p = max(cfg.validation_periods // ratio, n_tr + 2)
    return PlannedExperiment(v.name, "validation", v.purpose, ms, 0, 1, phase, n_p, n_tr, noise,
                             ("validation",), shaped=v.same_input and shaped,
                             amplitude=float(v.amplitude))


def experiment_schedule(cfg: ExperimentConfig, ts_s: float, *,
                        validation_sets: tuple[ValidationSet, ...] = VALIDATION_SETS,
                        gain: ExcitationGain | None = None) -> ExperimentSchedule:
    """Return every experiment of a run: pilot, detection, identification, validation.

    Parameters
    ----------
    cfg : ExperimentConfig
        The experiment configuration.
    ts_s : float
        Sampling time of the plant (s).
    validation_sets : tuple of ValidationSet
        The validation data sets after the identification experiment (default
        :data:`VALIDATION_SETS`, the three of Sec. 6.2.2).
    gain : ExcitationGain, optional
        Per-line amplitude factor of every experiment but the pilot: the excitation with
        another controller in the loop (issue 21, :mod:`inferctl.experiment.loop_gain`).
        Applied to each base multisine, so the detection, the shaped identification input and
        the validation sets all carry it.

    Returns
    -------
    ExperimentSchedule
        The entries, in the order they are made.

    Examples
    --------
    >>> cfg = ExperimentConfig(2010, 1.0, 1.0, 499.0, 1.25, "random", 40.0, 40.0, 2, 5, 40)
    >>> [e.name for e in experiment_schedule(cfg, 1e-3).entries]  # doctest: +NORMALIZE_WHITESPACE
    ['pilot', 'detection_1', 'detection_2', 'identification_1', 'identification_2', 'new_noise',
     'new_phases', 'offset_grid']
    """
    spec = cfg.spec(ts_s)
    n_tr, M = cfg.n_transient_periods, cfg.n_realizations
    n_det = cfg.detection_periods
    ident = spec.design(cfg.seed_of("id_phases"))
    shaped = n_det > 0
    out = [PlannedExperiment("pilot", "pilot", "first FRF, to tune K_exp (Sec. 4.5.2); run with "
                             "K_exp_pilot", spec.design(cfg.seed_of("pilot_phases")), 0, 1, 0,
                             PILOT_PERIODS, n_tr, cfg.seed_of("pilot_noise"),
                             ("pilot_phases", "pilot_noise"))]
    if n_det > 0:
        ph, nz = cfg.seed_of("bla_phases"), cfg.seed_of("bla_noise")
        out += [PlannedExperiment(name, "detection", "nonlinear-distortion detection: one "
                                  "random-phase realization of the identification lines (BLA)",
                                  ident, m, M, ph, n_det, n_tr, nz + m,
                                  ("id_phases", "bla_phases", "bla_noise"))
                for m, name in enumerate(_names("detection", M))]
    ph, nz = cfg.seed_of("id_realizations"), cfg.seed_of("id_noise")
    out += [PlannedExperiment(name, "identification", "identification data (Sec. 2.2.3, 4.5.3), "
                              "one realization (distorted lines lowered after the detection)",
                              ident, m, M, ph, cfg.identification_periods, n_tr, nz + m,
                              ("id_phases", "id_realizations", "id_noise"), shaped=shaped)
            for m, name in enumerate(_names("identification", M))]
    out += [_validation_entry(v, cfg, spec, ident, shaped) for v in validation_sets]
    if cfg.dense_period_s > 0:  # the dense fifth data set (issue 16 item 4), from [validation]
        factor = max(1, round(cfg.dense_period_s / cfg.period_s))
        dense = ValidationSet(DENSE_NAME, "validation: dense low-frequency lines, so a lightly damped "
                              "mode's peak cannot fall between lines (docs/validation.md)",
                              period_factor=factor,
                              dense=DenseGrid(cfg.dense_period_s, cfg.dense_f_max_hz))
        out.append(_validation_entry(dense, cfg, spec, ident, shaped))
    if cfg.low_amplitude > 0:  # the plant at a lower level: its amplitude dependence (issue 16)
        low = ValidationSet(LOW_AMPLITUDE_NAME, "validation: the identification input at "
                            f"{cfg.low_amplitude:g} of its amplitude, new noise: the set must cover "
                            "the plant at lower levels too (docs/validation.md section 13)",
                            same_input=True, amplitude=cfg.low_amplitude)
        out.append(_validation_entry(low, cfg, spec, ident, shaped))
    if gain is not None:  # another controller in the loop: keep the plant input's spectrum
        out = [e if e.group == "pilot" else replace(e, base=gain.apply(e.base)) for e in out]
    return ExperimentSchedule(tuple(out))


Progress = Callable[[str, float], None]


def run_planned(plant: Plant, controller: Any, entry: PlannedExperiment, *,
                shaped: Multisine | None = None, periodicity: Periodicity = "warn",
                progress: Progress | None = None) -> ExperimentResult:
    """Run one planned experiment on a plant (:func:`~inferctl.experiment.run_experiment`).

    Parameters
    ----------
    plant : Plant
        The twin, a recorded plant or hardware.
    controller : object
        The controller in the loop.
    entry : PlannedExperiment
        The experiment.
    shaped : Multisine, optional
        The shaped identification excitation (for shaped entries).
    periodicity : {"warn", "raise", "ignore"}
        Transient check of the FRF estimate.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    ExperimentResult
        The record and its FRF.
    """
    return run_experiment(plant, controller, entry.excitation(shaped), n_periods=entry.n_periods,
                          n_transient=entry.n_transient, seed=entry.noise_seed,
                          periodicity=periodicity, progress=progress)


def run_group(plant: Plant, controller: Any, entries: tuple[PlannedExperiment, ...], *,
              shaped: Multisine | None = None, progress: Progress | None = None) -> Realizations:
    """Run the realizations of one group (detection or identification) and average them (BLA).

    Parameters
    ----------
    plant : Plant
        The twin, a recorded plant or hardware.
    controller : object
        The controller in the loop (``K_exp``).
    entries : tuple of PlannedExperiment
        The group's entries (:meth:`ExperimentSchedule.group`), realization 0 first.
    shaped : Multisine, optional
        The shaped identification excitation (for shaped entries).
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    Realizations
        As :func:`~inferctl.experiment.shaping.run_realizations`.
    """
    e0 = entries[0]
    return run_realizations(plant, controller, e0.excitation(shaped), n_realizations=len(entries),
                            n_periods=e0.n_periods, n_transient=e0.n_transient,
                            phase_seed=e0.phase_seed, noise_seed=e0.noise_seed, progress=progress)
