"""inferctl: identification for robust inferential control.

Implements the method of Grassens (2010), "System identification for robust
inferential control applied to a prototype motion system" (TU/e), on a digital
twin of its flexible-beam setup.  Frequencies are in Hz at every user-facing
surface and in rad/s inside the library; every name says which.

The names below are the curated entry points (``import inferctl as ic; ic.hinfsyn``);
each subpackage lists its own in ``__all__``:

- plant and experiment: :class:`DigitalTwin`, :func:`design_multisine`,
  :func:`run_experiment`, :class:`RecordedPlant`, :func:`save_record`, :func:`load_record`,
  :class:`Truth` (the capability of a plant with known dynamics: ``plant.truth``),
  :func:`stream_seed` (the seed of one random stream of a run);
- LTI core: :class:`FrequencyResponse`, :class:`GeneralizedPlant`, :func:`lft_lower`,
  :func:`hinf_norm`;
- design: :class:`Weights`, :func:`design_kexp`, :func:`margins`, :func:`four_block_plant`,
  :func:`nine_block_plant`, :func:`hinfsyn`, :func:`design_nominal`, :func:`J4`, :func:`J9`,
  :func:`dc_prefilter`, :func:`best_achievable`;
- identification: :func:`identify_control_relevant` (the whole Ch. 4 on a user's FRF),
  :func:`control_relevant_factors`, :func:`fit_control_relevant`, :func:`select_order`, the
  options :class:`IdentificationOptions`, :class:`FitOptions`, :class:`LawsonOptions`;
- norms and robustness: :func:`hinf_norm`, :func:`linf_norm`, :func:`ncf_margin`, :func:`h2syn`,
  :func:`mixed_sensitivity_plant`;
- model validation (Ch. 6): :func:`run_validation_experiments` (the four data sets of Sec. 6.2.2),
  :func:`validate_identified` (an identified model against experiments),
  :func:`validate_model` (a dual-Youla model set against data sets), :func:`dual_youla_identified`,
  :func:`datasets_from_experiments`, :class:`ValidationData`, :class:`ValidationOptions`,
  :class:`ValidationResult` (its ``overbound_u.weight``, ``overbound_z.weight`` are ``W_u``, ``W_z``);
- robust control (Ch. 7): :class:`BlockStructure`, :func:`full_block`, :func:`mu_bounds`,
  :func:`skewed_mu`, :func:`worst_case_performance` (``J_WC``), :func:`dk_iteration`
  (:class:`DKOptions`), :func:`design_robust` (:class:`RobustOptions`, :class:`RobustDesign`:
  ``K4_RP``, ``K9_RP`` and Table 7.1);
- the main job: :func:`load_config`, :func:`run_pipeline`;
- thread policy (one BLAS thread per process unless the user chose otherwise):
  :func:`apply_thread_policy`, :func:`blas_threads`, :class:`ThreadPolicy`.

The names are loaded on first use (PEP 562 ``__getattr__``), so ``import inferctl`` and the
``inferctl --help`` command do not load numpy, scipy or python-control.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from inferctl._version import __version__

if TYPE_CHECKING:
    from inferctl._threads import ThreadPolicy, apply_thread_policy, blas_threads
    from inferctl.design import (
        J4,
        J9,
        Weights,
        best_achievable,
        dc_prefilter,
        design_kexp,
        design_nominal,
        four_block_plant,
        nine_block_plant,
    )
    from inferctl.design.h2syn import H2SynthesisResult, h2syn
    from inferctl.design.hinfsyn import hinfsyn
    from inferctl.design.margins import margins
    from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
    from inferctl.design.ncf_margin import NcfMargin, ncf_margin
    from inferctl.errors import (
        AssumptionError,
        ConvergenceError,
        DataError,
        InferctlError,
        ShapeError,
    )
    from inferctl.experiment import (
        RecordedPlant,
        design_multisine,
        load_record,
        run_experiment,
        run_validation_experiments,
        save_record,
    )
    from inferctl.experiment.schedule import stream_seed
    from inferctl.experiment.truth import Truth
    from inferctl.identify import (
        CRFit,
        FitOptions,
        IdentificationOptions,
        LawsonOptions,
        control_relevant_factors,
        fit_control_relevant,
        identify_control_relevant,
        select_order,
    )
    from inferctl.lti.frd import FrequencyResponse
    from inferctl.lti.genplant import GeneralizedPlant
    from inferctl.lti.lft import lft_lower
    from inferctl.lti.norms import hinf_norm, linf_norm
    from inferctl.pipeline import RunConfig, load_config, run_pipeline
    from inferctl.plant import DigitalTwin, TwinParams
    from inferctl.robust import (
        BlockStructure,
        DKOptions,
        DKResult,
        MuBounds,
        RobustDesign,
        RobustOptions,
        SkewedMu,
        WorstCase,
        design_robust,
        dk_iteration,
        full_block,
        mu_bounds,
        skewed_mu,
        worst_case_performance,
    )
    from inferctl.validate import (
        ValidationData,
        ValidationOptions,
        ValidationResult,
        datasets_from_experiments,
        dual_youla_identified,
        validate_identified,
        validate_model,
    )

#: Public name -> the module that defines it (imported on first access).
_LAZY: dict[str, str] = {
    "AssumptionError": "inferctl.errors",
    "BlockStructure": "inferctl.robust",
    "CRFit": "inferctl.identify",
    "ConvergenceError": "inferctl.errors",
    "DKOptions": "inferctl.robust",
    "DKResult": "inferctl.robust",
    "DataError": "inferctl.errors",
    "DigitalTwin": "inferctl.plant",
    "FitOptions": "inferctl.identify",
    "FrequencyResponse": "inferctl.lti.frd",
    "GeneralizedPlant": "inferctl.lti.genplant",
    "H2SynthesisResult": "inferctl.design.h2syn",
    "IdentificationOptions": "inferctl.identify",
    "InferctlError": "inferctl.errors",
    "LawsonOptions": "inferctl.identify",
    "J4": "inferctl.design",
    "J9": "inferctl.design",
    "MuBounds": "inferctl.robust",
    "NcfMargin": "inferctl.design.ncf_margin",
    "RecordedPlant": "inferctl.experiment",
    "Truth": "inferctl.experiment.truth",
    "RobustDesign": "inferctl.robust",
    "RobustOptions": "inferctl.robust",
    "RunConfig": "inferctl.pipeline",
    "ShapeError": "inferctl.errors",
    "SkewedMu": "inferctl.robust",
    "ThreadPolicy": "inferctl._threads",
    "TwinParams": "inferctl.plant",
    "ValidationData": "inferctl.validate",
    "ValidationOptions": "inferctl.validate",
    "ValidationResult": "inferctl.validate",
    "Weights": "inferctl.design",
    "WorstCase": "inferctl.robust",
    "apply_thread_policy": "inferctl._threads",
    "best_achievable": "inferctl.design",
    "blas_threads": "inferctl._threads",
    "control_relevant_factors": "inferctl.identify",
    "datasets_from_experiments": "inferctl.validate",
    "dc_prefilter": "inferctl.design",
    "design_kexp": "inferctl.design",
    "design_multisine": "inferctl.experiment",
    "design_nominal": "inferctl.design",
    "design_robust": "inferctl.robust",
    "dk_iteration": "inferctl.robust",
    "dual_youla_identified": "inferctl.validate",
    "fit_control_relevant": "inferctl.identify",
    "four_block_plant": "inferctl.design",
    "full_block": "inferctl.robust",
    "h2syn": "inferctl.design.h2syn",
    "hinf_norm": "inferctl.lti.norms",
    "hinfsyn": "inferctl.design.hinfsyn",
    "identify_control_relevant": "inferctl.identify",
    "lft_lower": "inferctl.lti.lft",
    "linf_norm": "inferctl.lti.norms",
    "load_config": "inferctl.pipeline",
    "load_record": "inferctl.experiment",
    "stream_seed": "inferctl.experiment.schedule",
    "margins": "inferctl.design.margins",
    "mixed_sensitivity_plant": "inferctl.design.mixed_sensitivity",
    "mu_bounds": "inferctl.robust",
    "ncf_margin": "inferctl.design.ncf_margin",
    "nine_block_plant": "inferctl.design",
    "run_experiment": "inferctl.experiment",
    "run_pipeline": "inferctl.pipeline",
    "run_validation_experiments": "inferctl.experiment",
    "save_record": "inferctl.experiment",
    "select_order": "inferctl.identify",
    "skewed_mu": "inferctl.robust",
    "validate_identified": "inferctl.validate",
    "validate_model": "inferctl.validate",
    "worst_case_performance": "inferctl.robust",
}

__all__ = [
    "J4",
    "J9",
    "AssumptionError",
    "BlockStructure",
    "CRFit",
    "ConvergenceError",
    "DKOptions",
    "DKResult",
    "DataError",
    "DigitalTwin",
    "FitOptions",
    "FrequencyResponse",
    "GeneralizedPlant",
    "H2SynthesisResult",
    "IdentificationOptions",
    "InferctlError",
    "LawsonOptions",
    "MuBounds",
    "NcfMargin",
    "RecordedPlant",
    "RobustDesign",
    "RobustOptions",
    "RunConfig",
    "ShapeError",
    "SkewedMu",
    "ThreadPolicy",
    "Truth",
    "TwinParams",
    "ValidationData",
    "ValidationOptions",
    "ValidationResult",
    "Weights",
    "WorstCase",
    "__version__",
    "apply_thread_policy",
    "best_achievable",
    "blas_threads",
    "control_relevant_factors",
    "datasets_from_experiments",
    "dc_prefilter",
    "design_kexp",
    "design_multisine",
    "design_nominal",
    "design_robust",
    "dk_iteration",
    "dual_youla_identified",
    "fit_control_relevant",
    "four_block_plant",
    "full_block",
    "h2syn",
    "hinf_norm",
    "hinfsyn",
    "identify_control_relevant",
    "lft_lower",
    "linf_norm",
    "load_config",
    "load_record",
    "margins",
    "mixed_sensitivity_plant",
    "mu_bounds",
    "ncf_margin",
    "nine_block_plant",
    "run_experiment",
    "run_pipeline",
    "run_validation_experiments",
    "save_record",
    "select_order",
    "skewed_mu",
    "stream_seed",
    "validate_identified",
    "validate_model",
    "worst_case_performance",
]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'inferctl' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
