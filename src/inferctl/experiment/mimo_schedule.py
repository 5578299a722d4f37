"""The MIMO experiments of a run as one schedule, and a plant that serves MIMO records (issue 20).

:func:`mimo_schedule` is a pure function of the experiment options and the channel names: the
orthogonal multisine design of the identification (:func:`~inferctl.experiment.mimo_multisine.
design_orthogonal_multisine`, ``n_exp`` experiments) and the validation design (the same lines,
new random phases, new noise: Sec. 6.2.2 "new phases"), each experiment one
:class:`MimoPlannedExperiment` with its record name, periods and noise seed.  The twin runs the
entries (:func:`run_mimo_group`), ``inferctl plan`` writes their ``r_u`` as signal files, and a
:class:`RecordedMimoPlant` serves the records back to :func:`run_mimo_group` by matching ``r_u``,
so the recorded run computes the same FRFs (bit-identical records give bit-identical FRFs).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import DataError
from inferctl.experiment.mimo_frf import MimoClosedLoopFRF, mimo_closed_loop_frf
from inferctl.experiment.mimo_multisine import OrthogonalMultisine, design_orthogonal_multisine
from inferctl.experiment.mimo_records import MimoPlant, MimoSignalRecord, validate_mimo_record
from inferctl.experiment.schedule import stream_seed

__all__ = ["MimoExperimentOptions", "MimoPlannedExperiment", "MimoSchedule", "RecordedMimoPlant",
           "mimo_schedule", "run_mimo_group"]


@dataclass(frozen=True)
class MimoExperimentOptions:
    """Options of the MIMO experiments (``[mimo]`` of the configuration; Hz, s, A).

    Attributes
    ----------
    period_s : float
        Multisine period (s).
    f_min_hz, f_max_hz : float
        Excited band (Hz).
    rms_a : float
        rms of each input's excitation (A).
    matrix : str
        ``"dft"`` or ``"hadamard"`` (:func:`~inferctl.experiment.mimo_multisine.orthogonal_matrix`).
    n_periods, n_transient : int
        Periods applied and dropped per identification experiment.
    validation_n_periods : int
        Periods applied per validation experiment (same transient).
    """

    period_s: float
    f_min_hz: float
    f_max_hz: float
    rms_a: float
    matrix: str
    n_periods: int
    n_transient: int
    validation_n_periods: int


@dataclass(frozen=True, eq=False)
class MimoPlannedExperiment:
    """One closed-loop experiment of the MIMO schedule.

    Attributes
    ----------
    name : str
        Record name (``mimo_identification_0``, ...).
    group : str
        ``"identification"`` or ``"validation"``.
    design : OrthogonalMultisine
        Its group's design.
    index : int
        The experiment of ``design`` (``r_u = design.signals(index, n_periods)``).
    n_periods, n_transient : int
        Periods applied and dropped.
    noise_seed : int
        Seed of the twin's noise for this experiment.
    """

    name: str
    group: str
    design: OrthogonalMultisine
    index: int
    n_periods: int
    n_transient: int
    noise_seed: int

    def r_u(self) -> NDArray[np.float64]:
        """Return the excitation ``(n_periods * N, m)`` (A)."""
        return self.design.signals(self.index, self.n_periods)


@dataclass(frozen=True, eq=False)
class MimoSchedule:
    """Every MIMO experiment of a run, in the order they run.

    Attributes
    ----------
    entries : tuple of MimoPlannedExperiment
        Identification experiments, then validation experiments.
    """

    entries: tuple[MimoPlannedExperiment, ...]

    def group(self, name: str) -> tuple[MimoPlannedExperiment, ...]:
        """Return the entries of one group, in order.

        Parameters
        ----------
        name : str
            ``"identification"`` or ``"validation"``.

        Returns
        -------
        tuple of MimoPlannedExperiment
            Its experiments (at least one).

        Raises
        ------
        DataError
            For a group without entries.
        """
        out = tuple(e for e in self.entries if e.group == name)
        if not out:
            raise DataError(f"the MIMO schedule has no {name!r} experiment")
        return out


def mimo_schedule(input_names: Sequence[str], ts_s: float, options: MimoExperimentOptions,
                  seed: int) -> MimoSchedule:
    """Return the MIMO schedule of a run (module docstring).

    Parameters
    ----------
    input_names : sequence of str
        The ``m`` inputs.
    ts_s : float
        Sampling time (s).
    options : MimoExperimentOptions
        Grid, amplitude, matrix and periods.
    seed : int
        Master seed; the phases and noise come from the streams ``mimo_phases``,
        ``mimo_noise``, ``mimo_validation_phases``, ``mimo_validation_noise``.

    Returns
    -------
    MimoSchedule
        ``n_exp`` identification and ``n_exp`` validation experiments.

    Examples
    --------
    >>> opts = MimoExperimentOptions(0.25, 4.0, 496.0, 0.9, "hadamard", 6, 2, 10)
    >>> s = mimo_schedule(("a1", "a3"), 1e-3, opts, 2010)
    >>> [e.name for e in s.entries]
    ['mimo_identification_0', 'mimo_identification_1', 'mimo_validation_0', 'mimo_validation_1']
    """
    ident = design_orthogonal_multisine(tuple(input_names), ts_s=ts_s, period_s=options.period_s,
                                        f_min_hz=options.f_min_hz, f_max_hz=options.f_max_hz,
                                        rms=options.rms_a, seed=stream_seed(seed, "mimo_phases"),
                                        matrix=options.matrix)
    val = ident.realization(stream_seed(seed, "mimo_validation_phases"))
    entries: list[MimoPlannedExperiment] = []
    for group, design, n_per, stream in (
            ("identification", ident, options.n_periods, "mimo_noise"),
            ("validation", val, options.validation_n_periods, "mimo_validation_noise")):
        base = stream_seed(seed, stream)
        entries.extend(MimoPlannedExperiment(f"mimo_{group}_{e}", group, design, e, n_per,
                                             options.n_transient, base + e)
                       for e in range(design.n_experiments))
    return MimoSchedule(tuple(entries))


def run_mimo_group(plant: MimoPlant, controller: object,
                   entries: Sequence[MimoPlannedExperiment], *,
                   noise_bins: int | None = None) -> MimoClosedLoopFRF:
    """Run the experiments of one design on a plant and estimate the FRF matrix.

    Parameters
    ----------
    plant : MimoPlant
        The twin (:class:`~inferctl.plant.twin_channels.ChannelTwin`) or a
        :class:`RecordedMimoPlant`.
    controller : object
        The controller in the loop.
    entries : sequence of MimoPlannedExperiment
        All experiments of one design, in order.
    noise_bins : int, optional
        As :func:`~inferctl.experiment.mimo_frf.mimo_closed_loop_frf`.

    Returns
    -------
    MimoClosedLoopFRF
        The estimate with its covariance.

    Raises
    ------
    DataError
        For entries of different designs, or as :func:`~inferctl.experiment.mimo_frf.mimo_closed_loop_frf`.
    """
    if not entries or any(e.design is not entries[0].design for e in entries):
        raise DataError("run_mimo_group needs the experiments of one design")
    recs = [plant.run_closed_loop(controller, r_u=e.r_u(), seed=e.noise_seed) for e in entries]
    return mimo_closed_loop_frf(recs, entries[0].design, n_transient=entries[0].n_transient,
                                noise_bins=noise_bins)


class RecordedMimoPlant:
    """A MIMO plant that serves recorded experiments (``inferctl run --plant recorded``).

    ``run_closed_loop`` returns the record whose ``r_u`` equals the requested one (to
    ``rtol`` of its peak), each record once in the order given; the controller and seed cannot
    change recorded data and are ignored.  No truth.

    Parameters
    ----------
    records : mapping of str to record
        Named MIMO records, one sampling time and one set of channel names.
    rtol : float
        Relative tolerance of the ``r_u`` match.
    checks : mapping, optional
        Results of the record checks (``{name: RecordCheck}``), kept for the report.
    """

    def __init__(self, records: Mapping[str, Any], *, rtol: float = 1e-9,
                 checks: Mapping[str, Any] | None = None) -> None:
        if not records:
            raise DataError("RecordedMimoPlant needs at least one record")
        clean: dict[str, MimoSignalRecord] = {
            str(k): validate_mimo_record(v, name=f"record {k!r}") for k, v in records.items()}
        first = next(iter(clean.values()))
        for k, r in clean.items():
            if (r.ts_s, r.input_names, r.output_names, r.performance_names) != (
                    first.ts_s, first.input_names, first.output_names, first.performance_names):
                raise DataError(f"record {k!r}: sampling time or channel names differ from the "
                                "first record's")
        self._records = clean
        self._served = dict.fromkeys(clean, 0)
        self._rtol = float(rtol)
        self.checks = dict(checks or {})
        h = hashlib.sha256(repr((first.ts_s, first.input_names, first.output_names,
                                 first.performance_names)).encode())
        for k, r in clean.items():
            h.update(k.encode())
            for s in ("r_z", "r_y", "r_u", "u", "y", "z"):
                h.update(np.ascontiguousarray(getattr(r, s)).tobytes())
        self.digest = h.hexdigest()
        self.ts_s = first.ts_s
        self.input_names = first.input_names
        self.output_names = first.output_names
        self.performance_names = first.performance_names
        self.truth = None

    def run_closed_loop(self, controller: Any, r_z: ArrayLike | None = None,
                        r_y: ArrayLike | None = None, r_u: ArrayLike | None = None, *,
                        seed: int | None = None) -> MimoSignalRecord:
        """Return the record with this excitation (least served first).

        Parameters
        ----------
        controller, seed : object
            Ignored (recorded data).
        r_z, r_y : array_like, optional
            Must be absent or zero (the MIMO experiments excite ``r_u``).
        r_u : array_like
            The requested excitation ``(n, m)`` (A).

        Returns
        -------
        MimoSignalRecord
            The record.

        Raises
        ------
        DataError
            If no record has this excitation.
        """
        for name, v in (("r_z", r_z), ("r_y", r_y)):
            if v is not None and np.any(np.asarray(v, dtype=float) != 0):
                raise DataError(f"recorded MIMO experiments excite r_u only; {name} must be zero")
        if r_u is None:
            raise DataError("RecordedMimoPlant.run_closed_loop needs r_u")
        want = np.asarray(r_u, dtype=float)
        scale = max(float(np.max(np.abs(want), initial=0.0)), 1e-300)
        hits = [k for k, r in self._records.items()
                if r.r_u.shape == want.shape and np.max(np.abs(r.r_u - want)) <= self._rtol * scale]
        if not hits:
            raise DataError(f"no record has the requested r_u ({want.shape[0]} samples, "
                            f"{want.shape[1] if want.ndim == 2 else 1} channels); records: "
                            f"{', '.join(self._records)}")
        k = min(hits, key=lambda n: self._served[n])
        self._served[k] += 1
        return self._records[k]
