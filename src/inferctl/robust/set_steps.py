"""Step metrics over the validated model set: the worst over its boundary vertices (Ch. 6-7).

``J_WC`` bounds the frequency-domain criterion over the set; a user also wants to know how
the step of ``r_z`` (Fig. 7.3-7.4) degrades inside it.  No closed form exists for the worst
step over a set of dynamic perturbations, so the method is a *sample of the boundary*, stated
as such: the plants ``F_u(Q, diag(Delta_z, Delta_u))`` of eq. (6.25) with

    Delta_z = s_z A W_z,   Delta_u = s_u A W_u,   s_z, s_u in {-1, +1},   A in {1, A_30},

where ``W_z``, ``W_u`` are the overbounds (so ``|Delta| = |W|``: the set's boundary) and
``A_30`` is a first-order discrete all-pass with its pole at 30 Hz (a phase rotation of the
perturbation without changing its size).  That gives 8 plants; each controller is simulated
on each of them (the loops are stable when ``mu < 1`` on the set, i.e. ``J_WC`` finite), and
the metrics reported are the worst: the largest ``|final/step - 1|``, the largest overshoot
and the longest 2 % settling time.  A sample is a lower estimate of the worst case, never a
bound.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import control
import numpy as np

from inferctl.design.nominal import step_responses
from inferctl.design.problems import inferential_loop, shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.lti.ssops import is_stable
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.validate.interconnect import plant_from_delta_ss
from inferctl.validate.youla import dual_youla_identified

__all__ = ["SetStepMetrics", "set_step_metrics", "vertex_perturbations"]

#: Pole of the all-pass phase rotation of the vertex perturbations (Hz).
ALLPASS_HZ = 30.0


@dataclass(frozen=True)
class SetStepMetrics:
    """Worst step metrics of ``z`` over the boundary sample of the model set (module docstring).

    Attributes
    ----------
    n_plants : int
        Vertex plants simulated (8), and ``n_unstable`` of them were unstable in the loop.
    n_unstable : int
        Loops that were unstable (a robustly stable controller has none).
    final_rel_worst : float
        Largest ``|z(end)/step - 1|``.
    overshoot_pct_worst : float
        Largest overshoot (% of the step).
    settling_time_s_worst : float
        Longest 2 % settling time (s; ``inf`` if a response never settles).
    """

    n_plants: int
    n_unstable: int
    final_rel_worst: float
    overshoot_pct_worst: float
    settling_time_s_worst: float


def vertex_perturbations(W_z: control.LTI, W_u: control.LTI, ts_s: float
                         ) -> list[tuple[control.StateSpace, control.StateSpace]]:
    """Return the 8 boundary perturbations ``(Delta_z, Delta_u)`` of the module docstring.

    Parameters
    ----------
    W_z, W_u : control.LTI
        Overbounds, discrete at ``ts_s``.
    ts_s : float
        Sampling time (s).

    Returns
    -------
    list of (control.StateSpace, control.StateSpace)
        Stable SISO perturbations with ``|Delta| = |W|`` on the unit circle.
    """
    p = math.exp(-2.0 * math.pi * ALLPASS_HZ * ts_s)
    allpass = control.ss(control.tf([-p, 1.0], [1.0, -p], ts_s))  # (1 - p z)/(z - p): |A| = 1
    one = control.ss([], [], [], [[1.0]], ts_s)
    wz, wu = control.ss(W_z), control.ss(W_u)
    return [(control.series(a, wz) * sz, control.series(a, wu) * su)
            for a in (one, allpass) for sz in (1.0, -1.0) for su in (1.0, -1.0)]


def set_step_metrics(model: control.StateSpace, kexp: control.StateSpace, weights: Weights,
                     W_u: control.LTI, W_z: control.LTI, shaped: Mapping[str, control.StateSpace], *,
                     step_m: float, t_step_s: float, t_end_s: float) -> dict[str, SetStepMetrics]:
    """Worst ``z`` step metrics of each controller over the boundary sample of the set.

    Parameters
    ----------
    model : control.StateSpace
        Identified physical model ``u -> [z, y]`` (discrete), the set's nominal model.
    kexp : control.StateSpace
        Experimental controller (final, SISO) of the dual-Youla parametrization (Thm 6.1).
    weights : Weights
        Synthesis weights (``W1``, ``alpha``, ``beta1``).
    W_u, W_z : control.LTI
        Overbounds of the validated set, model time base.
    shaped : mapping
        Shaped controllers ``K_s`` (SISO or 1x2), model time base.
    step_m, t_step_s, t_end_s : float
        The step of Fig. 7.3-7.4: height (m), time (s), end of the simulation (s).

    Returns
    -------
    dict of SetStepMetrics
        Per controller name.
    """
    tb = timebase_of(model)
    if not isinstance(tb, Discrete):
        raise DataError("set_step_metrics needs the discrete identified model")
    dy = dual_youla_identified(model, shaped_controller(kexp, weights), weights)
    scale = control.ss([], [], [], np.diag([1.0 / weights.alpha, 1.0]), tb.ts_s)
    plants = [control.series(plant_from_delta_ss(dy, dz, du), scale)
              for dz, du in vertex_perturbations(W_z, W_u, tb.ts_s)]
    out: dict[str, SetStepMetrics] = {}
    for name, Ks in shaped.items():
        finals, overs, settles, unstable = [], [], [], 0
        for Gs in plants:  # shaped plant [alpha Gz W1; Gy W1] / alpha with K_s: the same loop as G, K
            if not _loop_stable(Gs, Ks):
                unstable += 1
                continue
            r = step_responses(Gs, {name: Ks}, step_m=step_m, t_step_s=t_step_s, t_end_s=t_end_s,
                               ts_s=tb.ts_s)[name]
            finals.append(abs(r.metrics_z.final_m / step_m - 1.0))
            overs.append(r.metrics_z.overshoot_pct)
            settles.append(r.metrics_z.settling_time_s)
        out[name] = SetStepMetrics(len(plants), unstable,
                                   max(finals) if finals else math.inf,
                                   max(overs) if overs else math.inf,
                                   max(settles) if settles else math.inf)
    return out


def _loop_stable(Gs: control.StateSpace, Ks: control.StateSpace) -> bool:
    """Check the internal stability of the loop ``[Gz; Gy]``, ``K`` (eq. 3.11), by its state matrix."""
    return bool(is_stable(inferential_loop(Gs, Ks)))
