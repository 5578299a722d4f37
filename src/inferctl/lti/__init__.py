"""inferctl.lti: the linear time-invariant core (bottom of the package's import graph).

Time bases (:mod:`~inferctl.lti.timebase`), frequency-response data
(:class:`FrequencyResponse`, the one grid evaluator :meth:`FrequencyResponse.from_system`),
state-space helpers and the one stability result (:mod:`~inferctl.lti.ssops`), minimal
realizations (:mod:`~inferctl.lti.realization`), spurious Nyquist-pole cleanup
(:mod:`~inferctl.lti.spurious`), the one generalized-plant type
(:class:`GeneralizedPlant`) with the LFTs and the star product (:mod:`~inferctl.lti.lft`),
coprime factorizations (:mod:`~inferctl.lti.coprime`), Riccati equations
(:mod:`~inferctl.lti.riccati`), bilinear maps (:mod:`~inferctl.lti.bilinear`) and system norms
(:mod:`~inferctl.lti.norms`).
"""

from inferctl.lti.bilinear import c2d, d2c
from inferctl.lti.coprime import LeftCoprime, RightCoprime, coinner_lcf, normalized_lcf, normalized_rcf
from inferctl.lti.coprime_checks import (
    GridCheck,
    bezout_residual,
    factorization_residual,
    is_coinner,
    is_inner,
)
from inferctl.lti.frd import FrequencyResponse, stack
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import internal_stability, lft_lower, lft_upper, star_product
from inferctl.lti.norms import h2_norm, hankel_norm, hinf_norm
from inferctl.lti.realization import minimal_realization
from inferctl.lti.riccati import RiccatiResult, care, care_stabilizing
from inferctl.lti.smith import gramian_factors, hankel_singular_values
from inferctl.lti.spurious import NyquistPoleCleanup, remove_nyquist_poles
from inferctl.lti.ssops import (
    as_statespace,
    gramians,
    is_stable,
    make_ss,
    ss_data,
    system_stability,
)
from inferctl.lti.stability import StabilityResult, stability_of_matrix
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, same_timebase, timebase_of

__all__ = [
    "Continuous",
    "Discrete",
    "FrequencyResponse",
    "GeneralizedPlant",
    "GridCheck",
    "LeftCoprime",
    "NyquistPoleCleanup",
    "RiccatiResult",
    "RightCoprime",
    "StabilityResult",
    "TimeBase",
    "as_statespace",
    "bezout_residual",
    "c2d",
    "care",
    "care_stabilizing",
    "coinner_lcf",
    "d2c",
    "factorization_residual",
    "gramian_factors",
    "gramians",
    "h2_norm",
    "hankel_norm",
    "hankel_singular_values",
    "hinf_norm",
    "internal_stability",
    "is_coinner",
    "is_inner",
    "is_stable",
    "lft_lower",
    "lft_upper",
    "make_ss",
    "minimal_realization",
    "normalized_lcf",
    "normalized_rcf",
    "remove_nyquist_poles",
    "same_timebase",
    "ss_data",
    "stability_of_matrix",
    "stack",
    "star_product",
    "system_stability",
    "timebase_of",
]
