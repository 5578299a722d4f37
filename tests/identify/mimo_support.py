"""Data of the MIMO identification tests: synthetic plants of known order, the twin's loops.

``rational_plant``: a random stable discrete plant ``u -> [z; y1; y2]`` of McMillan degree
``m nu`` with generic ``B`` (controllability indices all ``nu``, the generic case), so that
the common-degree RMFD of order ``m nu`` represents it exactly.  ``twin_controller`` is
``K_exp`` of eq. (4.19) per loop (a1 <- s1, a3 <- s3; a2 without feedback), the controller of
``tests/experiment/_mimo_sim.py`` (both from ``tests/helpers/twin_kexp.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from helpers.twin_kexp import TS
from helpers.twin_kexp import kexp_per_loop as twin_controller
from inferctl.design.mimo_nominal import MimoNominalDesign, design_nominal_mimo
from inferctl.design.mimo_weights import MimoWeights, mimo_weights_for_plant
from inferctl.experiment.mimo_frf import MimoClosedLoopFRF, run_mimo_experiments
from inferctl.experiment.mimo_multisine import OrthogonalMultisine, design_orthogonal_multisine
from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import mimo_control_relevant_factors
from inferctl.identify.mimo_fit import MimoCRFit, MimoFitOptions, fit_mimo_control_relevant
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.plant.twin_channels import ChannelTwin

__all__ = ["TS", "IdentifiedTwin", "closed_loop_frf", "identified_a1_a3", "rational_plant",
           "static_dynamic_controller", "twin_controller"]


def rational_plant(m: int, nu: int, seed: int) -> control.StateSpace:
    """Stable plant with 3 outputs ``[z; y1; y2]`` and ``m`` inputs, McMillan degree ``m nu``."""
    rng = np.random.default_rng(seed)
    n = m * nu
    A = np.zeros((n, n))
    for i in range(n // 2):
        r, th = 0.6 + 0.35 * rng.random(), np.pi * (0.05 + 0.8 * rng.random())
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = r * np.array([[np.cos(th), -np.sin(th)],
                                                              [np.sin(th), np.cos(th)]])
    if n % 2:
        A[-1, -1] = 0.5
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((3, n))
    D = 0.1 * rng.standard_normal((3, m))
    return control.ss(A, B, C, D, TS)


def static_dynamic_controller(m: int, seed: int = 7) -> control.StateSpace:
    """``K(z) = K0 (z - 0.5) / (z - 0.9)``, ``K0`` random ``m x 2`` of size 0.1."""
    K0 = 0.1 * np.random.default_rng(seed).standard_normal((m, 2))
    return control.ss(0.9 * np.eye(2), np.eye(2), 0.4 * K0, K0, TS)


def closed_loop_frf(G: control.StateSpace, K: control.StateSpace, w: np.ndarray
                    ) -> tuple[FrequencyResponse, np.ndarray]:
    """Exact ``[G; I] (I + K Gy)^{-1}`` (``Gy`` the last two rows) and ``G`` on the grid."""
    m = G.ninputs
    Gfr = FrequencyResponse.from_system(G, w)
    Gf = Gfr.data
    Kf = FrequencyResponse.from_system(K, w).data
    Si = np.linalg.inv(np.eye(m) + Kf @ Gf[:, 1:, :])
    T = np.concatenate([Gf @ Si, Si], axis=1)
    outs = ("z", "y1", "y2", *(f"u{i}" for i in range(m)))
    return FrequencyResponse(w, T, outs, tuple(f"r_u{i}" for i in range(m)), Gfr.timebase), Gf




@dataclass(frozen=True)
class IdentifiedTwin:
    """The chain of the twin tests up to the nominal designs (:func:`identified_a1_a3`)."""

    ct: ChannelTwin
    K: control.StateSpace
    design: OrthogonalMultisine
    res: MimoClosedLoopFRF
    fit: MimoCRFit
    W: MimoWeights
    des: MimoNominalDesign


def identified_a1_a3() -> IdentifiedTwin:
    """``a1, a3 / s1, s3`` on the linear-bracket twin: experiments, fit, weights, designs.

    Orthogonal multisine experiments under ``K_exp`` per loop (6 periods, 2 dropped), the
    control-relevant RMFD fit of order 18 (4 Lawson iterations), the weights from the measured
    plant FRF and ``K4_NP``/``K9_NP`` on the identified model (``test_mimo_identified_design.py``,
    ``test_mimo_validation_twin.py``).
    """
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("a1_a3")
    K = twin_controller(twin, "a1_a3")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4.0, f_max_hz=496.0,
                                    rms=0.9, seed=1, matrix="hadamard")
    res = run_mimo_experiments(ct, K, d, n_periods=6, n_transient=2, seed=5, noise_bins=0)
    fit = fit_mimo_control_relevant(
        mimo_control_relevant_factors(res.closed_loop, K, 1), order=18,
        options=MimoFitOptions(lawson=LawsonOptions(n_lawson=4, max_gn=10),
                               weighting="covariance"), input_names=ct.input_names)
    W = mimo_weights_for_plant(res.plant, n_y=2, model=fit.model)
    des = design_nominal_mimo(fit.model, W, n_z=1, gamma_rel_tol=1e-2)
    return IdentifiedTwin(ct, K, d, res, fit, W, des)
