"""The model set's robust plants, and ``J_WC`` refined near the peaks of its skewed-mu curve (Ch. 7).

``J_WC(P, K)`` of Table 7.1 is the peak over frequency of the skewed-mu upper bound (Def. 7.1);
:func:`~inferctl.robust.design_robust` evaluates it on an analysis grid, which can step over a
lightly damped peak.  :func:`refine_worst_case` evaluates the bound again on fine grids around
the largest local maxima, so that ``J_WC`` is an upper bound at more frequencies (which is what
a comparison with the true plant's criterion, Sec. 7.2, needs).  :func:`robust_set_plants`
builds the robust four- and nine-block plants with their block structures as
:func:`~inferctl.robust.design_robust` does.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import control
import numpy as np

from inferctl._parallel import map_tasks
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.problems import as_controller_12, shaped_controller
from inferctl.design.weights import Weights
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.certify import WorstCaseInterval, certify_worst_case
from inferctl.robust.design import TABLE_7_1_ROWS, RobustDesign, with_frequency
from inferctl.robust.dk import DKInfo
from inferctl.robust.plants import robust_four_block_plant, robust_nine_block_plant
from inferctl.robust.worst_case import WorstCase, worst_case_performance
from inferctl.validate.interconnect import uncertain_plant_weighted
from inferctl.validate.youla import dual_youla_identified

__all__ = ["refine_worst_case", "robust_set_plants"]

#: A robust generalized plant with the block structure of its uncertainty and performance channels.
SetPlant = tuple[GeneralizedPlant, BlockStructure]


def robust_set_plants(model: control.StateSpace, kexp: control.StateSpace, weights: Weights,
                      W_u: control.LTI, W_z: control.LTI) -> dict[str, SetPlant]:
    """Return the robust plants ``P4``, ``P9`` of the validated set and their block structures.

    The model set is the identified model with dual-Youla perturbations around ``K_exp``
    (Thm 6.1, eq. (6.25)-(6.27)) bounded by the overbounds ``W_u``, ``W_z`` (Sec. 6.3); the
    plants are those of :func:`~inferctl.robust.design_robust` (same calls, same numbers).

    Parameters
    ----------
    model : control.StateSpace
        Identified model ``u -> [z, y]``.
    kexp : control.StateSpace
        Experimental controller (final, SISO).
    weights : Weights
        Synthesis weights.
    W_u, W_z : control.LTI
        Stable overbounds of ``|Delta_u|``, ``|Delta_z|``.

    Returns
    -------
    dict
        ``{"P4": (P4, structure), "P9": (P9, structure)}``.
    """
    dy = dual_youla_identified(model, shaped_controller(kexp, weights), weights)
    Q = uncertain_plant_weighted(dy, W_z, W_u)
    return {"P4": robust_four_block_plant(Q, weights), "P9": robust_nine_block_plant(Q, weights)}


def _peak_grid(upper: np.ndarray, omega_rad_s: np.ndarray, n_peaks: int, n_fine: int) -> np.ndarray:
    """Fine log grids between the neighbours of the largest local maxima (and the maximum)."""
    sig, om = np.asarray(upper, dtype=float), np.asarray(omega_rad_s, dtype=float)
    inner = np.flatnonzero((sig[1:-1] >= sig[:-2]) & (sig[1:-1] >= sig[2:])) + 1
    top = np.argsort(np.where(np.isfinite(sig), sig, -np.inf))[::-1][:1]
    peaks = np.unique(np.concatenate([inner[np.argsort(sig[inner])[::-1][:n_peaks]], top]))
    def seg(a: float, b: float) -> np.ndarray:  # log-spaced, linear from DC
        return np.geomspace(a, b, n_fine) if a > 0 else np.linspace(a, b, n_fine)

    fine = np.concatenate([seg(om[max(k - 1, 0)], om[min(k + 1, om.size - 1)]) for k in peaks])
    return np.unique(fine)


def _kstep_certificate(iv: WorstCaseInterval, dk: DKInfo) -> WorstCaseInterval:
    """Return the interval with the kept K-step's certificate (``J_WC <= a`` if its norm is).

    The synthesis re-checks the norm of the scaled closed loop at every frequency
    (:func:`inferctl.design.hinfsyn.hinfsyn`), so when it is at most the skewing ``a`` of its
    scaled plant, ``a`` is an upper bound by the argument of :mod:`inferctl.robust.certify`.
    """
    it = dk.iterations[dk.best_iteration]
    a, h = it.kstep_level, it.kstep_norm
    if not (math.isfinite(a) and math.isfinite(h) and h <= a and a < iv.upper):
        return iv
    return dataclasses.replace(iv, upper=float(max(a, iv.lower)), reason="")


@dataclass(frozen=True, eq=False)
class _RefineTask:
    """One finite ``J_WC`` to refine and (if ``certify``) certify; see :func:`refine_worst_case`."""

    name: str
    pset: str
    grid_value: WorstCase
    plant: SetPlant
    shaped: control.StateSpace
    dk: DKInfo | None
    j_nominal: float | None
    j_nominal_peak_hz: float | None
    certify: bool
    n_peaks: int
    n_fine: int
    rel_kstep: float


def _refine_one(t: _RefineTask) -> tuple[float, WorstCaseInterval | None]:
    """Return the refined ``J_WC`` and its certified interval (``None`` if not certified)."""
    w = t.grid_value
    P, st = t.plant
    K = as_controller_12(t.shaped, t.shaped.dt) if t.pset == "P9" else t.shaped
    fine = _peak_grid(w.upper_curve, w.omega_rad_s, t.n_peaks, t.n_fine)
    wf = worst_case_performance(P, K, st, fine)
    refined = max(w.value, wf.value)
    if not t.certify:
        return refined, None
    grid = with_frequency(np.union1d(w.omega_rad_s, fine), t.j_nominal_peak_hz)
    dk = t.dk
    if dk is not None:  # its D-K probes and D-scales: where its peaks are, warm start
        grid = np.union1d(grid, dk.probe_omega_rad_s)
    iv = None
    if dk is not None:
        # the K-step's own certificate first (no extra cost); the refitted one if it
        # is missing or leaves a gap above rel_kstep
        kc = _kstep_certificate(WorstCaseInterval(
            max(w.lower, wf.lower), math.inf, refined,
            float(wf.peak_freq_hz if wf.lower >= w.lower else w.peak_freq_hz), 0, 0,
            "", grid), dk)
        if math.isfinite(kc.upper) and kc.gap < t.rel_kstep:
            iv = kc
    if iv is None:
        iv = certify_worst_case(P, K, st, grid, warm=None if dk is None else dk.best_fits or None)
        if dk is not None:
            iv = _kstep_certificate(iv, dk)
    j_nom = t.j_nominal
    if j_nom is not None and math.isfinite(j_nom) and j_nom > iv.lower:
        # the nominal model is in the set: its criterion is a lower bound too
        iv = dataclasses.replace(iv, lower=float(j_nom), lower_freq_hz=float(t.j_nominal_peak_hz or 0.0))
    return (max(iv.upper, refined) if math.isfinite(iv.upper) else refined), iv


def refine_worst_case(rd: RobustDesign, plants: dict[str, SetPlant], *, n_peaks: int = 3,
                      n_fine: int = 16, certify: tuple[str, ...] | None = TABLE_7_1_ROWS,
                      rel_kstep: float = 0.01) -> RobustDesign:
    """Refine every finite ``J_WC`` near its peaks and certify it over all frequencies.

    Around the ``n_peaks`` largest local maxima of the upper bound (and its maximum) the bound
    is evaluated again on ``n_fine`` log-spaced points between the neighbouring grid
    frequencies; the value never decreases (on the default grid ``J_WC(P9, K9_NP)`` moved from
    7.1 to 8.8 between 120 and 150 points before this refinement).  On that grid with the
    nominal criterion's peak frequency, :func:`~inferctl.robust.certify.certify_worst_case`
    brackets ``J_WC`` over *every* frequency, ``[lower, upper]``; the reported ``J_WC`` is the
    certified ``upper`` (never below the true peak of the set between grid points), or the
    refined grid value where no level could be certified.

    Parameters
    ----------
    rd : RobustDesign
        The graded design (:func:`~inferctl.robust.design_robust`).
    plants : dict
        ``{"P4": (P4, structure), "P9": (P9, structure)}`` of :func:`robust_set_plants`.
    n_peaks, n_fine : int
        Local maxima refined, points per refined interval.
    certify : tuple of str, optional
        Controllers to certify (default: the rows of Table 7.1; ``None``: all).
    rel_kstep : float
        A D-K controller's K-step certificate (:func:`_kstep_certificate`) is kept without the
        refitted one when its gap is below this.

    Returns
    -------
    RobustDesign
        ``rd`` with the refined or certified ``J_wc`` and ``intervals`` (the curves in
        ``worst_case`` stay on the grid).
    """
    tasks: list[_RefineTask] = []
    intervals: dict[str, dict[str, WorstCaseInterval | None]] = {}
    for name, sets in rd.worst_case.items():
        intervals[name] = {}
        for pset, w in sets.items():
            if w is None:
                intervals[name][pset] = None
            elif not math.isfinite(w.value):
                # not robustly stable: a lower bound of mu_s is infinite where a model of the
                # set destabilizes (certified), else the interval is [lower, inf)
                intervals[name][pset] = WorstCaseInterval(w.lower, math.inf, w.value,
                                                          w.peak_freq_hz, 0, 0, w.reason)
            else:
                intervals[name][pset] = None  # its place in the order; set or removed below
                crit = "J9" if pset == "P9" else "J4"
                own = pset == ("P4" if name == Ctrl.K4_RP else "P9")
                tasks.append(_RefineTask(
                    name, pset, w, plants[pset], rd.shaped[name],
                    {Ctrl.K4_RP: rd.dk4, Ctrl.K9_RP: rd.dk9}.get(name) if own else None,
                    rd.J_model.get(name, {}).get(crit),
                    rd.J_model_peak_hz.get(name, {}).get(crit),
                    certify is None or name in certify, n_peaks, n_fine, rel_kstep))
    # the certificates are independent: every other one in a worker process (inferctl._parallel)
    J_wc = {n: dict(v) for n, v in rd.J_wc.items()}
    for t, (value, iv) in zip(tasks, map_tasks(_refine_one, tasks), strict=True):
        J_wc[t.name][t.pset] = value
        if iv is None:
            del intervals[t.name][t.pset]
        else:
            intervals[t.name][t.pset] = iv
    return dataclasses.replace(rd, J_wc=J_wc, intervals=intervals)
