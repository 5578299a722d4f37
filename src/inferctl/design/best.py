"""The best achievable nine-block design on a plant's own exact model (not in the thesis).

The thesis could not compute this: with the twin's full linear model the nine-block problem
(eq. 3.12-3.14) can be solved on the plant itself, which tells how close a controller
designed on an identified model comes to what is achievable on the real plant.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from inferctl.design.evaluate import PlantEvaluator, criteria_on_frd
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.problems import (
    final_controller,
    nine_block_plant,
    standard_controller,
    synthesis_form,
    tracking_kappa,
)
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import timebase_of

__all__ = ["BestAchievable", "best_achievable"]


@dataclass(frozen=True, eq=False)
class BestAchievable:
    """Result of :func:`best_achievable`.

    Attributes
    ----------
    K9 : control.StateSpace
        Final controller ``W1 K9_s`` (inputs ``[r_z, e_y]``) in the model's time base.
    gamma9 : float
        Achieved nine-block H-infinity norm on the model.
    J9_truth : float
        J9 (eq. 3.14) of ``K9`` on the plant's FRF, refined near the peaks (``inf`` if it
        could not be evaluated).
    n_states_model : int
        States of the model used.
    """

    K9: control.StateSpace
    gamma9: float
    J9_truth: float
    n_states_model: int


def best_achievable(G: control.StateSpace, weights: Weights, truth: FrequencyResponse, *,
                    evaluate: PlantEvaluator | None = None,
                    gamma_rel_tol: float = 1e-4) -> BestAchievable:
    """Synthesize ``K9`` on the plant's exact model and grade it on the plant's FRF.

    Parameters
    ----------
    G : control.StateSpace
        The plant's full linear model ``u -> [z, y]`` (e.g.
        :meth:`~inferctl.plant.twin.DigitalTwin.linear_model`).
    weights : Weights
        Weights of Sec. 4.5.2.
    truth : FrequencyResponse
        The plant's exact FRF on a dense grid.
    evaluate : callable, optional
        The plant's FRF at any frequencies (rad/s), to refine J9 near its peaks.
    gamma_rel_tol : float
        Tolerance of the gamma bisection.

    Returns
    -------
    BestAchievable
        Controller, gamma and J9 on the truth.
    """
    P9_syn, T = synthesis_form(nine_block_plant(G, weights), weights, tracking_kappa(weights, G))
    res = hinfsyn(P9_syn, gamma_rel_tol=gamma_rel_tol)
    K9 = final_controller(standard_controller(res.controller, T), weights, timebase_of(G))
    K9 = control.ss(K9.A, K9.B, K9.C, K9.D, K9.dt, inputs=["r_z", "e_y"], outputs=["u_c"])
    j9 = criteria_on_frd(truth, {"K9": K9}, weights, evaluate)["K9"]["J9"]
    return BestAchievable(K9, float(res.gamma), float(j9 if j9 is not None else np.inf),
                          int(G.nstates))
