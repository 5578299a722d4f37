"""inferctl.experiment: multisine design and nonparametric FRFs (thesis Sec. 2.2, 6.2.2).

MIMO (issue 20): orthogonal multisines (:mod:`~inferctl.experiment.mimo_multisine`), the FRF
matrix with its covariance and the BLA per channel pair (:mod:`~inferctl.experiment.mimo_frf`),
records named per channel (:mod:`~inferctl.experiment.mimo_records`) and their checks
(:mod:`~inferctl.experiment.mimo_records_check`).
"""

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
from inferctl.experiment.mimo_frf import (
    MimoBLA,
    MimoClosedLoopFRF,
    mimo_bla,
    mimo_closed_loop_frf,
    run_mimo_experiments,
)
from inferctl.experiment.mimo_multisine import (
    OrthogonalMultisine,
    design_orthogonal_multisine,
    orthogonal_matrix,
)
from inferctl.experiment.mimo_records import (
    MimoPlant,
    MimoSignalRecord,
    load_mimo_record,
    save_mimo_record,
    validate_mimo_record,
)
from inferctl.experiment.mimo_records_check import ExpectedMimoRecord, check_mimo_record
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
    "ExpectedMimoRecord",
    "ExperimentResult",
    "MimoBLA",
    "MimoClosedLoopFRF",
    "MimoPlant",
    "MimoSignalRecord",
    "Multisine",
    "MultisineSpec",
    "OrthogonalMultisine",
    "PeriodSpectra",
    "PeriodicityWarning",
    "Plant",
    "Record",
    "RecordTolerance",
    "RecordedPlant",
    "SignalRecord",
    "bla_from_experiments",
    "check_mimo_record",
    "check_record",
    "closed_loop_frf",
    "design_multisine",
    "design_orthogonal_multisine",
    "dtft",
    "experiment_seeds",
    "load_manifest",
    "load_mimo_record",
    "load_record",
    "load_recorded",
    "mimo_bla",
    "mimo_closed_loop_frf",
    "nine_block_frf",
    "odd_random_multisine",
    "orthogonal_matrix",
    "random_phase_realizations",
    "rect_window_spectrum",
    "run_bla_experiments",
    "run_experiment",
    "run_mimo_experiments",
    "run_validation_experiments",
    "save_mimo_record",
    "save_record",
    "schroeder_phases",
    "spectra",
    "validate_mimo_record",
    "validate_record",
    "validation_experiments",
]
