"""The identification experiment and the four validation data sets (thesis Sec. 2.2.3, 6.2.2).

Sec. 6.2.2 validates the model against four periodic closed-loop experiments:

``"identification"``
    the identification input of Sec. 4.5.3 (lines every 1 Hz, random phases);
``"new_noise"``
    the same input, a second measurement (new noise and disturbances);
``"new_phases"``
    the same lines with new random phases;
``"offset_grid"``
    lines shifted by half the line spacing (0.5 Hz for the 1 Hz grid), which needs
    a period twice as long (2 s) so that the shifted lines are harmonics of ``1/T``.

The last two are unrelated to the identification input, so they show whether the
identified model depends on the input signal.

Beyond the thesis, an optional fifth data set (issue 16, item 4):

``"dense_low"``
    lines every ``1/T_d`` Hz (default ``T_d = 20 s``: 0.05 Hz) from the identification's lowest
    line up to ``f_max_hz`` (default 30 Hz), with random phases (:class:`DenseGrid`).  A mode
    of damping ``zeta`` at ``f0`` has the half-power bandwidth ``2 zeta f0`` (0.16 Hz for the
    twin's 10 Hz rotational mode), narrower than the 0.5 Hz spacing of the four sets
    together: its peak can fall between two lines, where no data constrain the model set.
    For one resonance, ``|H|`` at a distance ``d`` from the peak is
    ``|H|_max / sqrt(1 + (d / (zeta f0))^2)``, so lines ``1/T_d`` apart bound the peak within
    ``sqrt(1 + (1 / (2 T_d zeta f0))^2)`` of the nearest line (1.10 at 10 Hz, ``zeta = 0.008``).
    docs/validation.md states the argument.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from inferctl._checks import as_positive_float
from inferctl.errors import DataError
from inferctl.experiment.frf import ClosedLoopFRF, Periodicity, closed_loop_frf
from inferctl.experiment.multisine import Multisine, PhaseMethod, design_multisine
from inferctl.experiment.protocol import Plant, Record, check_ts

__all__ = [
    "DATASET_NAMES",
    "DENSE_NAME",
    "DenseGrid",
    "ExperimentResult",
    "MultisineSpec",
    "experiment_seeds",
    "run_experiment",
    "run_validation_experiments",
    "validation_experiments",
]

DATASET_NAMES: tuple[str, ...] = ("identification", "new_noise", "new_phases", "offset_grid")
"""The four data sets of Sec. 6.2.2, in order."""

DENSE_NAME = "dense_low"
"""Name of the optional fifth data set: dense lines at low frequency (:class:`DenseGrid`)."""

_SEED_NAMES: tuple[str, ...] = (*DATASET_NAMES, DENSE_NAME)


@dataclass(frozen=True)
class DenseGrid:
    """The fifth validation data set: every harmonic of ``1/period_s`` up to ``f_max_hz``.

    Attributes
    ----------
    period_s : float
        Period ``T_d`` in s; the line spacing is ``1/T_d`` Hz (default 20 s: 0.05 Hz).  A
        resonance of damping ``zeta`` at ``f0`` Hz peaks at most
        ``sqrt(1 + (1 / (2 T_d zeta f0))^2)`` above the nearest line (module docstring).
    f_max_hz : float
        Highest line in Hz (default 30 Hz: below it the 0.5 Hz grid of the four thesis sets is
        coarser than the half-power bandwidth ``2 zeta f0`` of a mode with ``zeta = 0.008``).
    """

    period_s: float = 20.0
    f_max_hz: float = 30.0

    def __post_init__(self) -> None:
        """Check that the period and the band are positive."""
        as_positive_float(self.period_s, "period_s")
        as_positive_float(self.f_max_hz, "f_max_hz")

Progress = Callable[[str, float], None]
"""Progress callback ``progress(message, fraction_done)`` with ``0 <= fraction_done <= 1``."""


@dataclass(frozen=True)
class MultisineSpec:
    """Configuration of the identification multisine (defaults: thesis Sec. 2.2.3).

    Attributes
    ----------
    ts_s : float
        Sampling time in s (1 kHz).
    period_s : float
        Period in s (1 s: lines every 1 Hz).
    f_min_hz, f_max_hz : float or None
        Band in Hz (default: all lines up to Nyquist, DC and Nyquist excluded).
    rms : float
        RMS of the excitation (signal units of ``r_u``, A).
    phases : {"random", "schroeder", "crest"}
        Phase choice (thesis: random).
    harmonic_step : int
        Line spacing in harmonics of ``1/T``.
    """

    ts_s: float = 1e-3
    period_s: float = 1.0
    f_min_hz: float | None = None
    f_max_hz: float | None = None
    rms: float = 1.0
    phases: PhaseMethod = "random"
    harmonic_step: int = 1

    def design(self, seed: int | None, **overrides: Any) -> Multisine:
        """Design the multisine of this spec (``overrides`` go to :func:`design_multisine`)."""
        kwargs: dict[str, Any] = {
            "ts_s": self.ts_s, "period_s": self.period_s, "f_min_hz": self.f_min_hz,
            "f_max_hz": self.f_max_hz, "rms": self.rms, "phases": self.phases,
            "harmonic_step": self.harmonic_step, "seed": seed,
        }
        kwargs.update(overrides)
        return design_multisine(**kwargs)


def _spec_of(base: MultisineSpec | Mapping[str, Any]) -> MultisineSpec:
    if isinstance(base, MultisineSpec):
        return base
    if isinstance(base, Mapping):
        unknown = set(base) - set(MultisineSpec.__dataclass_fields__)
        if unknown:
            raise DataError(
                f"unknown multisine setting(s) {sorted(unknown)}; "
                f"known: {sorted(MultisineSpec.__dataclass_fields__)}"
            )
        return MultisineSpec(**base)
    # any attribute-bearing config object (e.g. a pipeline config section)
    return replace(MultisineSpec(), **{
        k: getattr(base, k) for k in MultisineSpec.__dataclass_fields__ if hasattr(base, k)
    })


def experiment_seeds(seed: int) -> dict[str, int]:
    """Independent seeds per data set: ``{name: {"phase": ..., "noise": ...}}`` flattened.

    Returns keys ``"<name>.phase"`` and ``"<name>.noise"`` for each of :data:`DATASET_NAMES`
    and :data:`DENSE_NAME`,
    derived with ``numpy.random.SeedSequence(seed).spawn`` (reproducible, independent).

    Parameters
    ----------
    seed : int
        Master seed.

    Returns
    -------
    dict
        ``{"<name>.phase": int, "<name>.noise": int}``.
    """
    # spawn keys (i,) do not depend on the count: the four thesis sets keep their seeds
    children = np.random.SeedSequence(int(seed)).spawn(2 * len(_SEED_NAMES))
    out: dict[str, int] = {}
    for i, name in enumerate(_SEED_NAMES):
        out[f"{name}.phase"] = int(children[2 * i].generate_state(1)[0])
        out[f"{name}.noise"] = int(children[2 * i + 1].generate_state(1)[0])
    # same input signal for the repeated measurement (Sec. 6.2.2)
    out["new_noise.phase"] = out["identification.phase"]
    return out


def validation_experiments(
    base: MultisineSpec | Mapping[str, Any] | Any = None, seed: int = 0, *,
    identification: Multisine | None = None, dense: DenseGrid | None = None,
) -> dict[str, Multisine]:
    """Return the four excitation signals of Sec. 6.2.2, keyed by :data:`DATASET_NAMES`.

    ``"new_noise"`` is the identification multisine itself (the same object: only the
    measurement noise differs, use ``experiment_seeds(seed)["new_noise.noise"]``).
    ``"new_phases"`` has the same lines and amplitudes, new random phases.
    ``"offset_grid"`` doubles the period and shifts the lines by half the line spacing
    ``harmonic_step / T`` (thesis: 0.5 Hz, period 2 s, lines 0.5, 1.5, ... Hz), with
    new random phases and the same rms.

    Parameters
    ----------
    base : MultisineSpec, mapping or config object, optional
        The identification design (default :class:`MultisineSpec`, thesis values).
    seed : int
        Master seed (see :func:`experiment_seeds`).
    identification : Multisine, optional
        The identification input actually used (e.g. that of an experiment already run); it
        is then also the ``"new_noise"`` input.  Default: designed from ``base`` and ``seed``.
    dense : DenseGrid, optional
        Also the fifth data set :data:`DENSE_NAME`: lines every ``1/dense.period_s`` Hz from
        the identification's lowest line to ``dense.f_max_hz``, random phases, the same rms.

    Returns
    -------
    dict of Multisine
        One excitation per name of :data:`DATASET_NAMES` (and :data:`DENSE_NAME`).
    """
    spec = _spec_of(MultisineSpec() if base is None else base)
    seeds = experiment_seeds(seed)
    ident = spec.design(seeds["identification.phase"]) if identification is None else identification
    new_phases = spec.design(seeds["new_phases.phase"], phases="random")
    line_hz = spec.harmonic_step / spec.period_s
    offset = spec.design(
        seeds["offset_grid.phase"], period_s=2 * spec.period_s, harmonic_step=2 * spec.harmonic_step,
        grid_offset_hz=line_hz / 2, phases="random",
    )
    out = {"identification": ident, "new_noise": ident, "new_phases": new_phases,
           "offset_grid": offset}
    if dense is not None:
        out[DENSE_NAME] = spec.design(
            seeds[f"{DENSE_NAME}.phase"], period_s=dense.period_s, harmonic_step=1,
            f_min_hz=float(ident.freqs_hz[0]), f_max_hz=dense.f_max_hz, phases="random")
    return out


@dataclass(frozen=True, eq=False)
class ExperimentResult:
    """One closed-loop experiment: the raw record, its FRF, the excitation and the noise seed.

    Attributes
    ----------
    record : Record
        The raw closed-loop record.
    frf : ClosedLoopFRF
        Its FRFs with covariance.
    multisine : Multisine
        The excitation.
    seed : int
        The noise seed.
    """

    record: Record
    frf: ClosedLoopFRF
    multisine: Multisine
    seed: int


def run_experiment(
    plant: Plant,
    controller: Any,
    multisine: Multisine,
    *,
    n_periods: int,
    n_transient: int,
    seed: int,
    amplitude: float = 1.0,
    periodicity: Periodicity = "warn",
    progress: Progress | None = None,
) -> ExperimentResult:
    """Excite ``r_u`` with ``n_periods`` periods of the multisine and estimate the FRF (Sec. 2.2.3).

    ``r_y = r_z = 0``; the record is passed to :func:`closed_loop_frf`, which drops
    ``n_transient`` periods and averages the rest.

    Parameters
    ----------
    plant : Plant
        The twin, a hardware driver or a :class:`RecordedPlant`.
    controller : Any
        Controller passed through to ``plant.run_closed_loop``.
    multisine : Multisine
        Excitation design; its sampling time must equal ``plant.ts_s``.
    n_periods, n_transient : int
        Periods applied and periods dropped (``n_periods - n_transient >= 2``).
    seed : int
        Noise seed passed to the plant.
    amplitude : float
        Scale factor on the multisine (``r_u = amplitude * multisine.signal(...)``).
    periodicity : {"warn", "raise", "ignore"}
        Transient check of :func:`spectra`.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    ExperimentResult
        The record, its FRFs with covariance, the excitation and the seed.

    Examples
    --------
    >>> import numpy as np
    >>> from inferctl.design.kexp import design_kexp
    >>> from inferctl.plant import DigitalTwin
    >>> twin = DigitalTwin.build()
    >>> K = design_kexp(twin.frf(2 * np.pi * np.arange(1.0, 500.0))["y", "u"]).K_discrete
    >>> ms = design_multisine(ts_s=twin.ts_s, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms=1.25)
    >>> res = run_experiment(twin, K, ms, n_periods=4, n_transient=1, seed=2)
    >>> res.frf.plant.shape, res.frf.n_periods_used
    ((2, 1), 3)
    """
    check_ts(float(plant.ts_s), multisine.ts_s, "plant", "multisine")
    n_p = int(n_periods)
    if n_p != n_periods or n_p - int(n_transient) < 2:
        raise DataError(
            f"need an integer n_periods with n_periods - n_transient >= 2, got n_periods="
            f"{n_periods!r}, n_transient={n_transient!r}"
        )
    ms = multisine.scaled(as_positive_float(amplitude, "amplitude"))
    r_u = ms.signal(n_p)
    zeros = np.zeros_like(r_u)
    if progress is not None:
        progress(f"closed-loop experiment: {n_p} periods of {ms.period_s:g} s", 0.0)
    record = plant.run_closed_loop(controller, zeros, zeros, r_u, seed=seed)
    if progress is not None:
        progress("estimating FRF", 0.9)
    frf = closed_loop_frf(record, ms, n_transient=n_transient, excitation="r_u",
                          periodicity=periodicity)
    if progress is not None:
        progress("done", 1.0)
    return ExperimentResult(record, frf, ms, seed)


def run_validation_experiments(
    plant: Plant,
    controller: Any,
    base: MultisineSpec | Mapping[str, Any] | Any = None,
    *,
    seed: int = 0,
    n_periods: int,
    n_transient: int,
    amplitude: float = 1.0,
    periodicity: Periodicity = "warn",
    progress: Progress | None = None,
    names: Sequence[str] | None = None,
    identification: Multisine | None = None,
    dense: DenseGrid | None = None,
) -> dict[str, ExperimentResult]:
    """Run the four experiments of Sec. 6.2.2 (keys :data:`DATASET_NAMES`), or some of them.

    ``n_periods`` and ``n_transient`` count periods of the identification signal; the
    offset-grid signal has a period twice as long and is run for half as many periods
    (at least ``n_transient_2 + 2``), so every experiment lasts about equally long.

    Parameters
    ----------
    plant : Plant
        The twin, a hardware driver or a :class:`RecordedPlant`.
    controller : Any
        Controller passed through to ``plant.run_closed_loop``.
    base : MultisineSpec, mapping or config object, optional
        The identification design (see :func:`validation_experiments`).
    seed : int
        Master seed (see :func:`experiment_seeds`).
    n_periods, n_transient : int
        Periods applied and dropped (of the identification signal).
    amplitude : float
        Scale factor on the multisines.
    periodicity : {"warn", "raise", "ignore"}
        Transient check of :func:`spectra`.
    progress : callable, optional
        ``progress(message, fraction_done)``.
    names : sequence of str, optional
        Run only these data sets (in the order of :data:`DATASET_NAMES`), e.g. all but
        ``"identification"`` when the identification experiment has already been run.
    identification : Multisine, optional
        The identification input actually used (see :func:`validation_experiments`).
    dense : DenseGrid, optional
        Also the fifth data set :data:`DENSE_NAME` (see :func:`validation_experiments`).

    Returns
    -------
    dict of ExperimentResult
        One experiment per name of :data:`DATASET_NAMES` (or of ``names``).

    Raises
    ------
    DataError
        For a name not in :data:`DATASET_NAMES` (or :data:`DENSE_NAME` with ``dense``).
    """
    known = (*DATASET_NAMES, DENSE_NAME) if dense is not None else DATASET_NAMES
    wanted = known if names is None else tuple(names)
    unknown = [n for n in wanted if n not in known]
    if unknown or not wanted:
        raise DataError(f"names must be a non-empty subset of {list(known)}, got {list(wanted)}")
    signals = validation_experiments(base, seed, identification=identification, dense=dense)
    seeds = experiment_seeds(seed)
    out: dict[str, ExperimentResult] = {}
    todo = [n for n in known if n in wanted]
    for i, name in enumerate(todo):
        ms = signals[name]
        ratio = max(1, round(ms.period_samples / signals["identification"].period_samples))
        n_tr = -(-int(n_transient) // ratio)
        n_p = max(int(n_periods) // ratio, n_tr + 2)
        sub = None
        if progress is not None:
            def sub(msg: str, frac: float, _i: int = i, _n: str = name) -> None:
                progress(f"{_n}: {msg}", (_i + frac) / len(todo))
        out[name] = run_experiment(
            plant, controller, ms, n_periods=n_p, n_transient=n_tr,
            seed=seeds[f"{name}.noise"], amplitude=amplitude, periodicity=periodicity,
            progress=sub,
        )
    return out
