"""inferctl.experiment: multisine design and nonparametric FRFs (thesis Sec. 2.2, 6.2.2)."""

from inferctl.experiment.bla import (
    BestLinearApproximation,
    bla_from_experiments,
    odd_random_multisine,
    random_phase_realizations,
    run_bla_experiments,
)
from inferctl.experiment.datasets import (
    DATASET_NAMES,
    DENSE_NAME,
    DenseGrid,
    ExperimentResult,
    MultisineSpec,
    experiment_seeds,
    run_experiment,
    run_validation_experiments,
    validation_experiments,
)
from inferctl.experiment.frf import (
    ClosedLoopFRF,
    PeriodicityWarning,
    PeriodSpectra,
    closed_loop_frf,
    dtft,
    nine_block_frf,
    rect_window_spectrum,
    spectra,
)
from inferctl.experiment.multisine import Multisine, design_multisine, schroeder_phases
from inferctl.experiment.plan import load_manifest, load_recorded
from inferctl.experiment.protocol import (
    Plant,
    Record,
    RecordedPlant,
    SignalRecord,
    load_record,
    save_record,
    validate_record,
)
from inferctl.experiment.records_check import RecordTolerance, check_record

__all__ = [
    "DATASET_NAMES",
    "DENSE_NAME",
    "BestLinearApproximation",
    "ClosedLoopFRF",
    "DenseGrid",
    "ExperimentResult",
    "Multisine",
    "MultisineSpec",
    "PeriodSpectra",
    "PeriodicityWarning",
    "Plant",
    "Record",
    "RecordTolerance",
    "RecordedPlant",
    "SignalRecord",
    "bla_from_experiments",
    "check_record",
    "closed_loop_frf",
    "design_multisine",
    "dtft",
    "experiment_seeds",
    "load_manifest",
    "load_record",
    "load_recorded",
    "nine_block_frf",
    "odd_random_multisine",
    "random_phase_realizations",
    "rect_window_spectrum",
    "run_bla_experiments",
    "run_experiment",
    "run_validation_experiments",
    "save_record",
    "schroeder_phases",
    "spectra",
    "validate_record",
    "validation_experiments",
]
