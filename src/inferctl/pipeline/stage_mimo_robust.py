"""Stages ``mimo_robust``, ``mimo_truth``: skewed-mu D-K on the MIMO set, the guarantee (issue 20 item 5).

``mimo_robust``: ``K9_RP`` and ``K4_RP`` by skewed-mu D-K iteration with full-block scalar
D-scales (eq. (7.5), (7.6); :func:`~inferctl.robust.mimo_design.design_robust_mimo`) on the
validated set (scalar overbounds, ``Delta_u`` column-scaled), and ``J_WC`` in ``[lower, upper]``
of the robust and the nominal controllers on every validation line.

``mimo_truth`` (twin only): the guarantee ``J(truth) <= J_WC`` of each controller with a finite
``J_WC``, on the analysis grid (where the truth lies inside the set), and the truth's coverage.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from inferctl.design.mimo_nominal import mimo_J4, mimo_J9
from inferctl.errors import ConvergenceError
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_mimo_plant import spectral_radius
from inferctl.report.sections_mimo import mimo_robust_section, mimo_truth_section
from inferctl.robust.dk import DKInfo, DKOptions
from inferctl.robust.mimo_analysis import mimo_worst_case
from inferctl.robust.mimo_design import MimoRobustOptions, design_robust_mimo
from inferctl.robust.worst_case import WorstCase

__all__: list[str] = []

#: The controllers graded, with their problem (``"nine"``: ``J9``, ``"four"``: ``J4``).
PROBLEM_OF = {"K9_RP": "nine", "K4_RP": "four", "K9_NP": "nine", "K4_NP": "four"}


@dataclass(frozen=True, eq=False)
class MimoRobustStage:
    """The robust designs.

    Attributes
    ----------
    shaped, controllers : dict of str to control.StateSpace
        ``K9_RP``/``K4_RP`` shaped (``K_s``) and final (``W1 K_s``), for the problems whose D-K
        found a robustly stable controller.
    dk : dict of str to DKInfo
        D-K diagnostics of those.
    worst_case : dict of str to WorstCase
        ``J_WC`` on the validation lines of ``K9_RP``, ``K4_RP``, ``K9_NP``, ``K4_NP``.
    failures : dict of str to str
        Why a robust design does not exist on the set (the D-K's message).
    """

    shaped: dict[str, control.StateSpace]
    controllers: dict[str, control.StateSpace]
    dk: dict[str, DKInfo]
    worst_case: dict[str, WorstCase]
    failures: dict[str, str]


@dataclass(frozen=True)
class MimoGuarantee:
    """``J(truth)`` against ``J_WC`` for one controller.

    Attributes
    ----------
    J_truth : float
        The criterion of the controller's problem on the twin's exact FRF on the analysis grid.
    J_wc : float
        ``J_WC`` (upper bound, ``inf`` when not robustly stable).
    holds : bool or None
        ``J_truth <= J_wc`` where ``J_wc`` is finite; ``None`` otherwise.
    truth_stable : bool
        The twin's exact linear loop is stable.
    """

    J_truth: float
    J_wc: float
    holds: bool | None
    truth_stable: bool


@dataclass(frozen=True, eq=False)
class MimoTruthStage:
    """The grading of the robust and nominal designs on the truth.

    Attributes
    ----------
    guarantees : dict of str to MimoGuarantee
        Per controller.
    truth_inside : float
        Fraction of the lines with the truth inside both overbounds (the guarantee applies there).
    """

    guarantees: dict[str, MimoGuarantee]
    truth_inside: float


def compute_mimo_robust(inp: StageInputs) -> MimoRobustStage:
    """``K9_RP``/``K4_RP`` by D-K on the validated MIMO set."""
    pl = inp.get(mimo_keys.MIMO_PLANT)
    fit = inp.get(mimo_keys.MIMO_IDENTIFICATION).fit
    nom, val = inp.get(mimo_keys.MIMO_NOMINAL), inp.get(mimo_keys.MIMO_VALIDATION)
    mi = inp.section(MimoSection)
    bz, bu = val.blocks
    dk = DKOptions(max_iter=mi.dk_max_iter, max_order=mi.dk_max_order,
                   gamma_rel_tol=mi.gamma_rel_tol)
    shaped: dict[str, control.StateSpace] = {}
    finals: dict[str, control.StateSpace] = {}
    infos: dict[str, DKInfo] = {}
    wcs: dict[str, WorstCase] = {}
    failures: dict[str, str] = {}
    problems = ("nine", "four") if mi.robust_problems == "both" else (mi.robust_problems,)
    for k, problem in enumerate(problems):
        name = "K9_RP" if problem == "nine" else "K4_RP"
        opts = MimoRobustOptions(dk=dk, dk_stride=mi.dk_stride, problems=(problem,),
                                 gamma_rel_tol=mi.gamma_rel_tol)
        try:
            rd = design_robust_mimo(fit.model, pl.kexp.K, pl.q, nom.weights, bz.overbound,
                                    bu.overbound, bz.gamma.omega_rad_s, nominal=nom.design,
                                    options=opts, scale_z=bz.scale, scale_u=bu.scale)
        except ConvergenceError as exc:
            failures[name] = str(exc)
            np_name = "K9_NP" if problem == "nine" else "K4_NP"
            Ks = nom.design.K9_s if problem == "nine" else nom.design.K4_s
            wcs[np_name] = mimo_worst_case(val.grid, nom.weights, Ks, bz.magnitude(),
                                           bu.magnitude(), model=fit.model, problem=problem,
                                           scale_z=bz.scale, scale_u=bu.scale)
        else:
            shaped.update(rd.shaped)
            finals.update(rd.controllers)
            infos.update(rd.dk)
            wcs.update(rd.worst_case)
        inp.progress(k + 1, len(problems))
    return MimoRobustStage(shaped, finals, infos, wcs, failures)


def mimo_robust_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_robust`` section of ``results.json``."""
    rd = mimo_keys.MIMO_ROBUST.of(out)
    wc = {name: {"upper": w.value, "lower": w.lower, "robustly_stable": w.robustly_stable,
                 "peak_hz": w.peak_freq_hz, "rs_peak": w.rs_peak, "reason": w.reason}
          for name, w in rd.worst_case.items()}
    dk = {name: {"peaks": [float(x) for x in info.best_peaks], "stop_reason": info.stop_reason,
                 "n_iter": len(info.iterations), "controller_order": int(rd.controllers[name].nstates)}
          for name, info in rd.dk.items()}
    return {"mimo_robust": {"J_wc": wc, "dk": dk, "failures": dict(rd.failures)}}


def compute_mimo_truth(inp: StageInputs) -> MimoTruthStage:
    """``J(truth)`` on the analysis grid against ``J_WC`` for each controller."""
    pl = inp.get(mimo_keys.MIMO_PLANT)
    nom, val = inp.get(mimo_keys.MIMO_NOMINAL), inp.get(mimo_keys.MIMO_VALIDATION)
    rd = inp.get(mimo_keys.MIMO_ROBUST)
    ct = pl.truth
    if ct is None:  # truth_only: not run without a truth
        raise RuntimeError("mimo_truth runs on a plant with a truth only")
    w = val.blocks[0].gamma.omega_rad_s
    frt = ct.frf(w)
    shaped = {"K9_NP": nom.design.K9_s, "K4_NP": nom.design.K4_s, **rd.shaped}
    final = {"K9_NP": nom.design.K9, "K4_NP": nom.design.K4, **rd.controllers}
    out: dict[str, MimoGuarantee] = {}
    for name, Ks in shaped.items():
        if name not in rd.worst_case:
            continue
        j = (mimo_J9(frt, nom.weights, Ks, n_z=pl.q) if PROBLEM_OF[name] == "nine"
             else mimo_J4(frt, nom.weights, Ks)).value
        wc = rd.worst_case[name].value
        holds = bool(j <= wc) if np.isfinite(wc) else None
        out[name] = MimoGuarantee(float(j), float(wc), holds,
                                  spectral_radius(ct, final[name]) < 1.0)
    inside = np.ones(w.size, bool)
    for b in val.blocks:
        if b.truth_norm is not None:
            inside &= b.truth_norm <= b.magnitude()
    inp.progress(1, 1)
    return MimoTruthStage(out, float(np.mean(inside)))


def mimo_truth_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_truth`` section of ``results.json``."""
    st = mimo_keys.MIMO_TRUTH.of(out)
    return {"mimo_truth": {
        "truth_inside_overbounds": st.truth_inside,
        "guarantee": {n: {"J_truth": g.J_truth, "J_wc": g.J_wc, "holds": g.holds,
                          "truth_stable": g.truth_stable} for n, g in st.guarantees.items()}}}


MIMO_ROBUST = Stage(
    name="mimo_robust", version="1", label="MIMO robust designs (skewed-mu D-K)",
    thesis="Ch. 7, eq. (7.5), (7.6)",
    what="K9_RP and K4_RP by skewed-mu D-K with full-block D-scales on the validated set; J_WC "
         "[lower, upper] of the robust and nominal controllers",
    needs=("mimo_plant", "mimo_identification", "mimo_nominal", "mimo_validation"),
    config=("mimo",), compute=compute_mimo_robust, results=mimo_robust_results,
    report=mimo_robust_section)

MIMO_TRUTH = Stage(
    name="mimo_truth", version="1", label="MIMO designs graded on the truth",
    thesis="Sec. 7.4", what="the guarantee J(truth) <= J_WC per controller on the twin's exact "
    "FRF, the truth's coverage of the set",
    needs=("mimo_plant", "mimo_nominal", "mimo_validation", "mimo_robust"), config=(),
    compute=compute_mimo_truth, results=mimo_truth_results, report=mimo_truth_section,
    cached=False, truth_only=True)
