"""Robust controllers ``K4_RP``, ``K9_RP`` by skewed-mu D-K iteration and Table 7.1 (thesis Ch. 7).

:func:`design_robust` takes the identified model, ``K_exp``, the synthesis weights and the
validated overbounds ``W_u``, ``W_z`` (Ch. 6), builds the model set in the coordinates of the
identification (:func:`inferctl.validate.youla.dual_youla_identified`,
:func:`inferctl.validate.interconnect.uncertain_plant_weighted`), the robust four- and nine-block
plants (:mod:`inferctl.robust.plants`), and runs skewed-mu D-K iteration (eq. (7.6)) on both.
Every controller is graded by ``J`` on the nominal model (``P4_CR``, ``P9_CR``, eq. (3.5),
(3.14)) and by ``J_WC`` on the sets (``P4``, ``P9``): the columns of Table 7.1.  Optionally the
DC-tracking variant ``K9_RP_dc = [c K1, K2]`` and reduced-order controllers are added.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl._parallel import run_beside
from inferctl.design.criteria import J4, J9
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.design.problems import (
    as_controller_12,
    final_controller,
    shaped_controller,
    standard_controller,
    synthesis_form,
)
from inferctl.design.tracking import low_frequency_grid_rad_s
from inferctl.design.weights import Weights
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.timebase import Discrete, timebase_of
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.certify import WorstCaseInterval
from inferctl.robust.dk import DKInfo, DKOptions, dk_iteration
from inferctl.robust.plants import robust_four_block_plant, robust_kappa, robust_nine_block_plant
from inferctl.robust.reduce import ReductionResult, reduce_controller
from inferctl.robust.worst_case import WorstCase, worst_case_performance
from inferctl.validate.interconnect import uncertain_plant_weighted
from inferctl.validate.youla import dual_youla_identified

__all__ = ["TABLE_7_1_ROWS", "RobustDesign", "RobustOptions", "design_robust", "robust_grid_rad_s",
           "with_frequency"]

Array = NDArray[np.float64]
TABLE_7_1_ROWS = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP, Ctrl.K4_RP, Ctrl.K9_RP)


@dataclass(frozen=True)
class RobustOptions:
    """Options of :func:`design_robust`.

    Attributes
    ----------
    dk : DKOptions
        D-K iteration options (its grid defaults to :attr:`freqs_hz`).
    freqs_hz : tuple of float, optional
        Analysis grid in Hz (default: ``n_freq`` log-spaced from 0.1 Hz to just below Nyquist,
        or to 1 kHz in continuous time).
    n_freq : int
        Points of the default grid.
    dc_tracking : bool
        Also grade ``K9_RP_dc = [c K1, K2]`` with ``c`` from the model's DC gain.
    reduce : bool
        Also reduce ``K4_RP`` and ``K9_RP`` (coprime balanced truncation) to the lowest order
        within ``reduce_rel_tol`` of their ``J_WC``.
    reduce_rel_tol : float
        Issue 9: 2 %.
    """

    dk: DKOptions = field(default_factory=DKOptions)
    freqs_hz: tuple[float, ...] | None = None
    n_freq: int = 150
    dc_tracking: bool = True
    reduce: bool = True
    reduce_rel_tol: float = 0.02


@dataclass(frozen=True, eq=False)
class RobustDesign:
    """Result of :func:`design_robust`.

    Attributes
    ----------
    controllers : dict of str to control.StateSpace
        Final controllers ``W1 K_s`` (``"K4_RP"``, ``"K9_RP"``, optional ``"K9_RP_dc"``,
        ``"K4_RP_red"``, ``"K9_RP_red"``).
    shaped : dict of str to control.StateSpace
        Their shaped versions ``K_s``, and those of the graded input controllers.
    dk4, dk9 : DKInfo
        D-K diagnostics (mu peak per iteration, D-scale orders, stop reason, time).
    J_model : dict
        ``{name: {"J4": float or None, "J9": float}}`` on the nominal model (``P4_CR``, ``P9_CR``).
    J_wc : dict
        ``{name: {"P4": float or None, "P9": float}}`` worst case over the sets.
    worst_case : dict
        ``{name: {"P4": WorstCase or None, "P9": WorstCase}}`` with the curves and reasons.
    reductions : dict of str to ReductionResult
        Reduction outcomes (orders tried, Hankel singular values).
    omega_rad_s : ndarray
        Analysis grid (rad/s).
    plants : dict of str to GeneralizedPlant
        ``"P4"``, ``"P9"``: the robust generalized plants.
    J_model_peak_hz : dict
        ``{name: {"J4": Hz or None, "J9": Hz}}``: where the nominal criterion peaks; the
        worst-case grid of that controller contains it (the nominal model is in the set, so
        ``J_WC >= J`` holds on the grid too, issue 18).
    intervals : dict
        ``{name: {"P4": WorstCaseInterval or None, "P9": ...}}``: ``J_WC`` certified over all
        frequencies, ``[lower, upper]`` (:func:`inferctl.robust.certify.certify_worst_case`);
        filled by :func:`inferctl.robust.refine.refine_worst_case`.
    J_thesis : dict
        With the tracking criterion (``weights.tracking``): ``{name: {"J9": ..., "J_wc": ...}}`` of
        the 1x2 controllers on the thesis's criterion (3.14), the price of tracking in the thesis's
        own terms (docs/tracking.md); empty with the thesis criterion.
    """

    controllers: dict[str, control.StateSpace]
    shaped: dict[str, control.StateSpace]
    dk4: DKInfo
    dk9: DKInfo
    J_model: dict[str, dict[str, float | None]]
    J_wc: dict[str, dict[str, float | None]]
    worst_case: dict[str, dict[str, WorstCase | None]]
    reductions: dict[str, ReductionResult]
    omega_rad_s: Array = field(repr=False)
    plants: dict[str, GeneralizedPlant] = field(repr=False, default_factory=dict)
    J_model_peak_hz: dict[str, dict[str, float | None]] = field(default_factory=dict)
    intervals: dict[str, dict[str, WorstCaseInterval | None]] = field(default_factory=dict)
    J_thesis: dict[str, dict[str, float]] = field(default_factory=dict)

    def table_7_1(self) -> list[tuple[str, float | None, float | None, float | None, float | None]]:
        """Rows ``(name, J(P4_CR), J(P9_CR), J_WC(P4), J_WC(P9))`` in the order of Table 7.1.

        Returns
        -------
        list of tuple
            ``None`` where a column does not apply (1x2 controllers on the four-block problem).
        """
        names = [n for n in (*TABLE_7_1_ROWS, Ctrl.K9_RP_DC, Ctrl.K4_RP_RED, Ctrl.K9_RP_RED)
                 if n in self.J_wc]
        return [(n, self.J_model[n]["J4"], self.J_model[n]["J9"], self.J_wc[n]["P4"],
                 self.J_wc[n]["P9"]) for n in names]


def robust_grid_rad_s(model: control.StateSpace, n_freq: int) -> Array:
    """Default analysis grid (rad/s): 0.1 Hz to just below Nyquist (or 1 kHz), log-spaced.

    Parameters
    ----------
    model : control.StateSpace
        The model (its time base sets the top).
    n_freq : int
        Number of points.

    Returns
    -------
    ndarray
    """
    tb = timebase_of(model)
    top_hz = 0.98 * tb.nyquist_rad_s / (2 * np.pi) if isinstance(tb, Discrete) else 1e3
    return 2 * np.pi * np.geomspace(0.1, top_hz, n_freq)


def _wc(P: GeneralizedPlant, st: BlockStructure, Ks: control.StateSpace, om: Array) -> WorstCase:
    return worst_case_performance(P, Ks, st, om)


def with_frequency(om: Array, peak_hz: float | None) -> Array:
    """Return the grid with a nominal criterion's peak frequency added (DC included as 0 rad/s).

    Parameters
    ----------
    om : ndarray
        Grid (rad/s), increasing.
    peak_hz : float or None
        Peak frequency (Hz); ``None`` or NaN leaves the grid alone.

    Returns
    -------
    ndarray
    """
    if peak_hz is None or not math.isfinite(peak_hz):
        return om
    w = 2 * np.pi * float(peak_hz)
    w = max(w, 0.0)  # DC itself: the closed loop's state space is evaluated there
    return np.union1d(om, [min(w, float(om[-1]) + 0.999 * max(w - float(om[-1]), 0.0))])


#: ``(reduce_rel_tol or None when not reducing, reduction grid in rad/s)``
ReduceOptions = tuple[float | None, Array]


def _reduced(P: GeneralizedPlant, st: BlockStructure, Ks: control.StateSpace, red: ReduceOptions,
             nine_block: bool) -> ReductionResult | None:
    """Reduce a D-K controller keeping ``J_WC`` on the reduction grid within tolerance."""
    rel_tol, om_red = red
    if rel_tol is None:
        return None

    def j(Kr: control.StateSpace) -> float:
        return _wc(P, st, as_controller_12(Kr, Kr.dt) if nine_block else Kr, om_red).value

    full = j(Ks)
    return reduce_controller(Ks, j, rel_tol=rel_tol, full_value=full) if math.isfinite(full) else None


def _four_block_chain(args: tuple[GeneralizedPlant, BlockStructure, DKOptions, ReduceOptions]
                      ) -> tuple[control.StateSpace, DKInfo, ReductionResult | None]:
    """D-K on the four-block set plant, then the reduction (module level: runs in a worker)."""
    P4, st4, dko, red = args
    r4 = dk_iteration(P4, st4, dko)
    return r4.controller, r4.info, _reduced(P4, st4, r4.controller, red, nine_block=False)


def _nine_block_chain(args: tuple[GeneralizedPlant, BlockStructure, control.StateSpace, Weights,
                                  DKOptions, ReduceOptions],
                      progress: Callable[[float, float], None] | None = None,
                      ) -> tuple[control.StateSpace, DKInfo, ReductionResult | None]:
    """D-K for the tracking criterion, then the reduction.

    The D-K runs on the transformed measurements (exact DC tracking on the set's nominal
    model) and the controller is mapped back to ``[r_z, e_y]`` (the same closed loops).
    """
    P9, st9, Q, weights, dko, red = args
    P9_syn, T9 = synthesis_form(P9, weights, robust_kappa(Q, weights))
    r9 = dk_iteration(P9_syn, st9, dko, progress=None if progress is None else
                      (lambda done, total: progress(0.85 * done / max(total, 1.0), 1.0)))
    K9s = standard_controller(r9.controller, T9)
    return K9s, r9.info, _reduced(P9, st9, K9s, red, nine_block=True)


def design_robust(
    model: control.StateSpace,
    kexp: control.StateSpace,
    weights: Weights,
    W_u: control.LTI,
    W_z: control.LTI,
    options: RobustOptions | None = None,
    *,
    nominal_shaped: dict[str, control.StateSpace] | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> RobustDesign:
    """Robust controllers by skewed-mu D-K iteration on the validated model set (Ch. 7).

    Parameters
    ----------
    model : control.StateSpace
        Identified physical model ``u -> [z, y]`` (the nominal model of the set).
    kexp : control.StateSpace
        Experimental controller (final, SISO; the controller of the dual-Youla set, Thm 6.1).
    weights : Weights
        Synthesis weights (as for the nominal designs).
    W_u, W_z : control.LTI
        Stable overbounds of ``|Delta_u|``, ``|Delta_z|`` (Sec. 6.3), model time base.
    options : RobustOptions, optional
        Grid, D-K options, variants.
    nominal_shaped : dict, optional
        Shaped nominal controllers to grade as well, e.g. ``{"K4_NP": K4_s, "K9_NP": K9_s}``.
    progress : callable, optional
        ``progress(done, total)`` with ``total = 1``: the K9_RP D-K iterations and reduction
        up to 0.8 (K4_RP's run beside them in a worker process, :mod:`inferctl._parallel`),
        the grading of every controller to 1.

    Returns
    -------
    RobustDesign

    Raises
    ------
    ConvergenceError
        No controller is robustly stable for the validated bound (message: best margin found).
    AssumptionError
        ``K_exp`` does not stabilize the model (the dual-Youla premise, Thm 6.1).

    Examples
    --------
    A closed-form model ``Gy = 10/((s+1)(s+10))``, ``Gz = 5(s+3)/((s+1)(s+10))`` with
    ``K_exp = 2(s+2)/(s(0.05 s+1))`` and constant overbounds ``|Delta_u| <= 0.2``,
    ``|Delta_z| <= 0.3`` (one D-K iteration, no reduction, to keep it short).  The references
    are the two statements of Table 7.1 that hold by construction: the nominal model is in the
    set, so ``J_WC >= J`` for every controller (up to the grid, 2 %), and the robust designs
    beat ``K_exp`` in the worst case:

    >>> import control
    >>> from inferctl.design import Weights
    >>> from inferctl.robust import DKOptions, RobustOptions, design_robust
    >>> G = control.ss([[0, 1], [-10, -11]], [[0], [1]], [[15, 5], [10, 0]], [[0], [0]])
    >>> K_exp = control.ss(control.tf([2, 4], [0.05, 1, 0]))
    >>> w = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)
    >>> opt = RobustOptions(n_freq=30, dk=DKOptions(max_iter=1), reduce=False, dc_tracking=False)
    >>> rd = design_robust(G, K_exp, w, control.tf([0.2], [1.0]), control.tf([0.3], [1.0]), opt)
    >>> [row[0] for row in rd.table_7_1()]
    ['K_exp', 'K4_RP', 'K9_RP']
    >>> all(rd.J_wc[n]["P9"] >= 0.98 * rd.J_model[n]["J9"] for n in rd.J_wc)
    True
    >>> rd.J_wc["K9_RP"]["P9"] < rd.J_wc["K_exp"]["P9"], rd.J_wc["K4_RP"]["P4"] < rd.J_wc["K_exp"]["P4"]
    (True, True)
    """
    opt = options or RobustOptions()
    om = (2 * np.pi * np.asarray(opt.freqs_hz, dtype=float) if opt.freqs_hz is not None
          else robust_grid_rad_s(model, opt.n_freq))
    # the tracking criterion's W_r peaks at DC: points below the grid for analysis and D-K
    low = low_frequency_grid_rad_s(weights.tracking, float(om[0]) / (2 * np.pi), 4)
    dko = (opt.dk if opt.dk.omega_rad_s is not None
           else dataclasses.replace(opt.dk, omega_rad_s=tuple(
               np.concatenate([low, om[:: max(1, om.size // 100)]]))))
    om_red = np.concatenate([low, om[:: max(1, om.size // 80)]])
    om = np.concatenate([low, om])
    ks_exp = shaped_controller(kexp, weights)
    dy = dual_youla_identified(model, ks_exp, weights)
    Q = uncertain_plant_weighted(dy, W_z, W_u)
    P4, st4 = robust_four_block_plant(Q, weights)
    P9, st9 = robust_nine_block_plant(Q, weights)
    def part(lo: float, hi: float) -> Callable[[float, float], None] | None:
        if progress is None:
            return None
        report = progress
        return lambda done, total: report(lo + (hi - lo) * done / max(total, 1.0), 1.0)

    # the two D-K chains are independent: K4_RP's in a worker process beside K9_RP's (which
    # reports progress); the same results as in sequence (inferctl._parallel)
    red_opt = (opt.reduce_rel_tol if opt.reduce else None, om_red)
    (K4s, dk4, red4), (K9s, dk9, red9) = run_beside(
        _four_block_chain, (P4, st4, dko, red_opt),
        lambda: _nine_block_chain((P9, st9, Q, weights, dko, red_opt), part(0.0, 0.8)))
    if progress is not None:
        progress(0.8, 1.0)
    tb = timebase_of(model)
    shaped: dict[str, control.StateSpace] = {Ctrl.K_EXP: ks_exp, **(nominal_shaped or {}),
                                             Ctrl.K4_RP: K4s, Ctrl.K9_RP: K9s}
    if opt.dc_tracking:
        shaped[Ctrl.K9_RP_DC] = scale_reference(K9s, dc_prefilter(model, final_controller(K9s, weights, tb)))
    reductions: dict[str, ReductionResult] = {}
    for name, red in ((Ctrl.K4_RP, red4), (Ctrl.K9_RP, red9)):
        if red is not None:
            reductions[name] = red
            shaped[name + "_red"] = red.reduced.controller
    J_model: dict[str, dict[str, float | None]] = {}
    J_wc: dict[str, dict[str, float | None]] = {}
    wcs: dict[str, dict[str, WorstCase | None]] = {}
    peaks: dict[str, dict[str, float | None]] = {}
    for i_ctrl, (name, Ks) in enumerate(shaped.items()):
        if progress is not None:
            progress(0.8 + 0.2 * i_ctrl / len(shaped), 1.0)
        siso = Ks.ninputs == 1
        c4 = J4(model, None, weights, K_s=Ks) if siso else None
        c9 = J9(model, None, weights, K_s=Ks)
        peaks[name] = {"J4": None if c4 is None else c4.peak_hz, "J9": c9.peak_hz}
        # the nominal model is in the set: its criterion's peak frequency is on the grid
        w4 = _wc(P4, st4, Ks, with_frequency(om, peaks[name]["J4"])) if siso else None
        w9 = _wc(P9, st9, as_controller_12(Ks, Ks.dt), with_frequency(om, c9.peak_hz))
        wcs[name] = {"P4": w4, "P9": w9}
        J_wc[name] = {"P4": None if w4 is None else w4.value, "P9": w9.value}
        J_model[name] = {"J4": None if c4 is None else c4.value, "J9": c9.value}
    finals = {n: final_controller(k, weights, tb) for n, k in shaped.items()
              if n.startswith((Ctrl.K4_RP, Ctrl.K9_RP))}
    J_thesis = _thesis_grades(model, Q, weights, shaped, om)
    return RobustDesign(finals, shaped, dk4, dk9, J_model, J_wc, wcs, reductions, om,
                        {"P4": P4, "P9": P9}, peaks, J_thesis=J_thesis)


def _thesis_grades(model: control.StateSpace, Q: control.StateSpace, weights: Weights,
                   shaped: dict[str, control.StateSpace], om: Array) -> dict[str, dict[str, float]]:
    """``J9`` and ``J_WC(P9)`` on the thesis's criterion (3.14) of the 1x2 tracking designs."""
    if weights.tracking is None:
        return {}
    thesis = weights.with_tracking(None)
    P9t, st9t = robust_nine_block_plant(Q, thesis)
    out: dict[str, dict[str, float]] = {}
    for name in (Ctrl.K9_NP, Ctrl.K9_RP):
        if name in shaped:
            Ks = as_controller_12(shaped[name], shaped[name].dt)
            out[name] = {"J9": J9(model, None, thesis, K_s=Ks).value, "J_wc": _wc(P9t, st9t, Ks, om).value}
    return out
