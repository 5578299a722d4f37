"""The robust stage's grading on the twin's truth (Sec. 7.2, Table 7.1, Fig. 7.4): twin runs only.

What only a plant with a known truth can give: the criteria of every controller on the twin's
exact FRF, closed-loop stability with the twin's exact model, the step responses run on the
twin, and the guarantee ``J(truth, K) <= J_WC(P, K)`` for every controller with a finite
``J_WC`` (the true system is in the validated set, so its performance is bounded by the worst
case; Sec. 7.2).  On recorded data (``plant.truth is None``) none of this is computed: the
stage keeps its model-based part (:mod:`inferctl.pipeline.stage_robust`) and says so.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, cast

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import closed_loop_rz
from inferctl.design.evaluate import StepRun, criteria_on_frd, stable_on_twin, step_on_twin
from inferctl.design.names import ControllerName as Ctrl
from inferctl.experiment.truth import Truth
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config_sections import StepSection
from inferctl.pipeline.control_stages import TruthGrading
from inferctl.pipeline.stage import StageInputs
from inferctl.pipeline.stages import seed_for

__all__: list[str] = []

#: Controllers graded in the robust stage that come from the ``nominal`` stage.
NOMINAL_NAMES: tuple[str, ...] = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP)
#: The nine-block criterion's name per model set.
_CRIT = {"P4": "J4", "P9": "J9"}
#: The note of a robust stage without truth (``results["robust"]["truth"]``).
NO_TRUTH_ROBUST = ("left out: the plant's exact FRF is unknown (recorded data), so the criteria "
                   "on the truth, the guarantee J(truth) <= J_WC, the conservatism against the "
                   "truth and the step runs on the plant are not computed (the designs, J on the "
                   "model and J_WC over the validated set are)")


@dataclass(frozen=True, eq=False)
class RobustTruthGrading:
    """Every controller of the robust stage graded on the twin.

    Attributes
    ----------
    J_truth : dict
        ``{name: {"J4": ..., "J9": ...}}`` on the twin's exact FRF (dense grid, refined);
        the nominal controllers' from the ``nominal`` stage.
    stable_on_twin : dict of str to bool
        Closed-loop stability with the twin's exact linear model.
    steps_twin : dict of StepRun
        Step responses of the robust controllers run on the twin (Fig. 7.4).
    twin_run_errors : dict of str to str
        Controllers whose step run on the twin diverged, with the reason.
    truth_rz_z_mag : dict of ndarray
        ``|r_z -> z|`` of the robust controllers with the twin's exact FRF on the response grid.
    grading_s : float
        Wall time (s).
    """

    J_truth: dict[str, dict[str, float | None]]
    stable_on_twin: dict[str, bool]
    steps_twin: dict[str, StepRun]
    twin_run_errors: dict[str, str]
    truth_rz_z_mag: dict[str, NDArray[np.float64]]
    grading_s: float


def _steps_on_twin(inp: StageInputs, twin: Truth, discrete: Mapping[str, control.StateSpace],
                   stable: Mapping[str, bool]) -> tuple[dict[str, StepRun], dict[str, str]]:
    """Step of ``r_z`` run on the twin (if stable); a run that diverges is reported, not raised."""
    s = inp.section(StepSection)
    on_twin: dict[str, StepRun] = {}
    errors: dict[str, str] = {}
    for k, K in discrete.items():
        try:
            on_twin[k] = step_on_twin(twin, K, step_m=s.step_m, t_step_s=s.t_step_s,
                                      t_end_s=s.t_end_s, seed=seed_for(inp.cfg, "step_noise"),
                                      stable=stable[k])
        except (ZeroDivisionError, FloatingPointError, OverflowError, ValueError) as exc:
            # the compiled twin kernel (fastmath) raises on a non-finite state: the run diverged
            e = np.empty(0)
            on_twin[k] = StepRun(e, e, e, e, e, None, None, stable=False)
            errors[k] = (f"the step run on the (nonlinear) twin diverged ({type(exc).__name__}) "
                         "although the linear closed loop with the twin's exact model is stable")
    return on_twin, errors


def grade_on_truth(inp: StageInputs, twin: Truth, truth: FrequencyResponse,
                   nominal: TruthGrading, robust_discrete: Mapping[str, control.StateSpace],
                   omega_rad_s: NDArray[np.float64]) -> RobustTruthGrading:
    """Grade the robust controllers on the twin, next to the nominal ones of the ``nominal`` stage.

    Parameters
    ----------
    inp : StageInputs
        The robust stage's inputs; reads ``weights``, ``[step]`` and the seed.
    twin : Truth
        The plant's truth (the twin).
    truth : FrequencyResponse
        Its exact FRF on the dense grid.
    nominal : TruthGrading
        The ``nominal`` stage's grading on the truth.
    robust_discrete : mapping
        The robust controllers at the twin's rate (well-conditioned realizations).
    omega_rad_s : ndarray
        Grid (rad/s) of the closed-loop magnitudes kept for Fig. 7.2.

    Returns
    -------
    RobustTruthGrading
        Criteria on the truth, stability, step runs.
    """
    t0 = time.perf_counter()
    w = inp.get(keys.WEIGHTS)
    stable = {k: stable_on_twin(twin, K) for k, K in robust_discrete.items()}
    J_truth = {**{k: nominal.J_truth[k] for k in NOMINAL_NAMES},
               **criteria_on_frd(truth, robust_discrete, w, twin.frf)}
    stable_all = {**{k: nominal.stable_on_twin[k] for k in NOMINAL_NAMES}, **stable}
    steps_twin, errors = _steps_on_twin(inp, twin, robust_discrete, stable)
    om = np.asarray(omega_rad_s, dtype=float)
    mag = {}
    for name, Kd in robust_discrete.items():  # as design.evaluate.closed_loop_responses
        cl_t = cast(FrequencyResponse, closed_loop_rz(truth, Kd))  # FRF data in, FRF data out
        mag[name] = np.interp(np.log(om), np.log(truth.omega_rad_s), np.abs(cl_t.data[:, 0, 0]))
    return RobustTruthGrading(J_truth, stable_all, steps_twin, errors, mag,
                              time.perf_counter() - t0)


def _num(x: float | None) -> float | None:
    return None if x is None else float(x)


def guarantee_table(J_wc: Mapping[str, Mapping[str, float | None]],
                    grading: RobustTruthGrading) -> dict[str, dict[str, Any]]:
    """Check the guarantee of Sec. 7.2 on the twin: ``J(truth, K) <= J_WC(P, K)``.

    For every controller and model set (``P4`` with ``J4``, ``P9`` with ``J9``) with a finite
    ``J_WC``: the twin must be stabilized and its criterion must not exceed the worst case.

    Parameters
    ----------
    J_wc : mapping
        ``{name: {"P4": ..., "P9": ...}}`` (refined, :func:`~inferctl.robust.refine_worst_case`).
    grading : RobustTruthGrading
        The grading on the twin.

    Returns
    -------
    dict
        ``{name: {"stable_on_truth", "J_truth", "J_wc", "holds", "slack", "slack_rel",
        "applies", "P4": {...} or None}}``; the top-level fields are those of ``P9``; ``slack``
        is ``J_wc - J_truth`` and ``slack_rel`` is ``J_wc / J_truth - 1``; ``applies`` is
        False where ``J_WC`` is infinite (no guarantee is given, ``holds`` is None).
    """
    out: dict[str, dict[str, Any]] = {}
    for name, wc in J_wc.items():
        stable = bool(grading.stable_on_twin.get(name, False))
        per: dict[str, dict[str, Any] | None] = {}
        for pset, crit in _CRIT.items():
            jwc = _num(wc.get(pset))
            jt = _num(grading.J_truth.get(name, {}).get(crit))
            if jwc is None:
                per[pset] = None
                continue
            applies = math.isfinite(jwc)
            holds = (stable and jt is not None and jt <= jwc) if applies else None
            slack = jwc - jt if applies and jt is not None and stable else None
            rel = jwc / jt - 1 if slack is not None and jt else None
            per[pset] = {"stable_on_truth": stable, "J_truth": jt if stable else None,
                         "J_wc": jwc, "applies": applies, "holds": holds, "slack": slack,
                         "slack_rel": rel}
        main = per["P9"] or {}
        out[name] = {**main, "P4": per.get("P4")}
    return out


def guarantee_failures(g: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Warnings for every controller and set whose guarantee fails (the truth escaped the set).

    Parameters
    ----------
    g : mapping
        :func:`guarantee_table`.

    Returns
    -------
    list of str
        One line per failure.
    """
    msgs = []
    for name, row in g.items():
        for pset, r in (("P9", row), ("P4", row.get("P4"))):
            if r and r.get("applies") and not r.get("holds"):
                why = ("not stable on the twin" if not r["stable_on_truth"] else
                       f"{_CRIT[pset]}(truth) = {r['J_truth']:.4g} > J_WC({pset}) = {r['J_wc']:.4g}")
                msgs.append(f"GUARANTEE FAILS for {name} on {pset}: {why}; the twin is not in the "
                            "validated model set (or the J_WC grid missed its peak)")
    return msgs
