"""inferctl: identification for robust inferential control.

Implements the method of Grassens (2010), "System identification for robust
inferential control applied to a prototype motion system" (TU/e), on a digital
twin of its flexible-beam setup.  Frequencies are in Hz at every user-facing
surface and in rad/s inside the library; every name says which.

The names below are the curated entry points (``import inferctl as ic; ic.hinfsyn``);
each subpackage lists its own in ``__all__``:

- plant and experiment: :class:`DigitalTwin`, :func:`design_multisine`,
  :func:`run_experiment`, :class:`RecordedPlant`, :func:`save_record`, :func:`load_record`;
- LTI core: :class:`FrequencyResponse`, :class:`GeneralizedPlant`, :func:`lft_lower`,
  :func:`hinf_norm`;
- design: :class:`Weights`, :func:`design_kexp`, :func:`margins`, :func:`four_block_plant`,
  :func:`nine_block_plant`, :func:`hinfsyn`, :func:`design_nominal`, :func:`J4`, :func:`J9`,
  :func:`dc_prefilter`, :func:`best_achievable`;
- identification: :func:`identify_control_relevant` (the whole Ch. 4 on a user's FRF),
  :func:`control_relevant_factors`, :func:`fit_control_relevant`, :func:`select_order`;
- norms and robustness: :func:`hinf_norm`, :func:`linf_norm`, :func:`ncf_margin`, :func:`h2syn`,
  :func:`mixed_sensitivity_plant`;
- the main job: :func:`load_config`, :func:`run_pipeline`.
"""

from inferctl._version import __version__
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
from inferctl.experiment import RecordedPlant, design_multisine, load_record, run_experiment, save_record
from inferctl.identify import (
    CRFit,
    FitOptions,
    IdentificationOptions,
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

__all__ = [
    "J4",
    "J9",
    "AssumptionError",
    "CRFit",
    "ConvergenceError",
    "DataError",
    "DigitalTwin",
    "FitOptions",
    "FrequencyResponse",
    "GeneralizedPlant",
    "H2SynthesisResult",
    "IdentificationOptions",
    "InferctlError",
    "NcfMargin",
    "RecordedPlant",
    "RunConfig",
    "ShapeError",
    "TwinParams",
    "Weights",
    "__version__",
    "best_achievable",
    "control_relevant_factors",
    "dc_prefilter",
    "design_kexp",
    "design_multisine",
    "design_nominal",
    "fit_control_relevant",
    "four_block_plant",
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
    "ncf_margin",
    "nine_block_plant",
    "run_experiment",
    "run_pipeline",
    "save_record",
    "select_order",
]
