"""inferctl.experiment: multisine design and nonparametric FRFs (thesis Sec. 2.2, 6.2.2)."""

from inferctl.experiment.datasets import (
    DATASET_NAMES,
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
from inferctl.experiment.protocol import (
    Plant,
    Record,
    RecordedPlant,
    SignalRecord,
    load_record,
    save_record,
    validate_record,
)

__all__ = [
    "DATASET_NAMES",
    "ClosedLoopFRF",
    "ExperimentResult",
    "Multisine",
    "MultisineSpec",
    "PeriodSpectra",
    "PeriodicityWarning",
    "Plant",
    "Record",
    "RecordedPlant",
    "SignalRecord",
    "closed_loop_frf",
    "design_multisine",
    "dtft",
    "experiment_seeds",
    "load_record",
    "nine_block_frf",
    "rect_window_spectrum",
    "run_experiment",
    "run_validation_experiments",
    "save_record",
    "schroeder_phases",
    "spectra",
    "validate_record",
    "validation_experiments",
]
