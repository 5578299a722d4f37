"""Which controller to deploy: the rule of issue 17/18 applied to the graded controllers.

The thesis ranks its controllers by the worst case ``J_WC`` over the validated model set
(Table 7.1, Sec. 7.2): ``J_WC`` is the performance *guaranteed* on every plant of the set, so
it is the figure to deploy by, provided the loop does what inferential control is for, put
``z`` where ``r_z`` asks (Sec. 4.5).  :func:`recommend_controller` applies, in order:

1. **robustly stable** on the validated set: a finite ``J_WC`` on ``P9`` or on ``P4``
   (``J_WC = inf`` when the skewed-mu robust-stability test fails, eq. 7.5);
2. **stable on the twin** when the run has a twin (a run on recorded data has none);
3. **tracks**: the final value of ``z`` within 1 % of the step on the model, and on the twin
   when there is one (:meth:`~inferctl.design.step_metrics.StepMetrics.tracks`);
4. among those, the smallest ``J_WC(P9)``.  Values within the tie tolerance of the smallest
   are a tie, which goes to the lowest controller order (the simplest to run), then to the
   name.  The tie tolerance is the reduction's accuracy plus :data:`TIE_MARGIN`
   (:func:`tie_tolerance`; 3 % with the default ``robust.reduce_rel_tol = 0.02``): the reduced
   controller is the lowest order whose ``J_WC`` on the reduction's grid is within
   ``reduce_rel_tol`` of the full one, so a robust design, its DC-scaled and its reduced
   version are one design at that accuracy and the choice among them must not follow the
   noise.  The margin is needed because the reduction stops *at* its tolerance: with a tie of
   exactly ``reduce_rel_tol`` the reduced controller sat on the edge of the tie, and the two
   BLAS kernels on the same records recommended different controllers (issue 16: K9_RP_red at
   1.0200 and 1.0192 times K9_RP_dc; the reported J_WC is on the refined grid, 0.06 % above
   the reduction's, and K9_RP_dc is up to 0.1 % below K9_RP).  Different designs (K4_RP,
   K9_NP, K9_RP) are 60-400 % apart.
If no controller passes 1-3, the best ``J_WC(P9)`` among those that pass 1-2 is returned with
the caveat ``"no controller tracks z"``; if none passes 1-2, the best ``J_WC(P9)`` of all with
the caveat that none is robustly stable (and stable on the twin).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from inferctl.design.step_metrics import StepMetrics
from inferctl.errors import DataError

__all__ = ["TIE_MARGIN", "TIE_RTOL", "TRACK_REL_TOL", "Candidate", "Recommendation",
           "eligibility", "recommend_controller", "tie_tolerance"]

#: Final value of ``z`` within this fraction of the step counts as tracking (issue 17).
TRACK_REL_TOL = 0.01
#: Margin of the tie above the reduction's accuracy (module docstring, rule 4).
TIE_MARGIN = 1e-2
#: The tie tolerance with the default reduction accuracy (``robust.reduce_rel_tol = 0.02``).
TIE_RTOL = 2e-2 + TIE_MARGIN


def tie_tolerance(reduce_rel_tol: float) -> float:
    """Relative tie tolerance of rule 4 for a reduction accuracy ``reduce_rel_tol``.

    Parameters
    ----------
    reduce_rel_tol : float
        The reduction's allowed relative increase of ``J_WC`` (``robust.reduce_rel_tol``).

    Returns
    -------
    float
        ``reduce_rel_tol + TIE_MARGIN``.

    Examples
    --------
    >>> round(tie_tolerance(0.02), 12) == TIE_RTOL
    True
    """
    return float(reduce_rel_tol) + TIE_MARGIN
NO_TRACKING = "no controller tracks z"


@dataclass(frozen=True)
class Candidate:
    """One graded controller.

    Attributes
    ----------
    name : str
        Controller name (``K9_RP``, ...).
    J_wc_p9, J_wc_p4 : float or None
        Worst case on the nine- and four-block model sets (``inf``: not robustly stable;
        ``None``: not evaluated).
    J_model : float or None
        ``J9`` on the nominal model.
    J_truth : float or None
        ``J9`` on the twin's exact FRF (``None`` without a twin or for an unstable loop).
    stable_on_twin : bool or None
        Closed-loop stability on the twin; ``None`` when the run has no twin.
    steps_model, steps_twin : StepMetrics or None
        Step figures of ``z`` on the model and on the twin (``None``: not run / unstable).
    order : int or None
        Controller order (number of states): the tie-break.
    """

    name: str
    J_wc_p9: float | None
    J_wc_p4: float | None
    J_model: float | None
    J_truth: float | None
    stable_on_twin: bool | None
    steps_model: StepMetrics | None
    steps_twin: StepMetrics | None
    order: int | None = None


@dataclass(frozen=True)
class Recommendation:
    """The controller to deploy and why.

    Attributes
    ----------
    name : str
        The recommended controller.
    reason : str
        One sentence: the rule it won by.
    J_wc_p9 : float or None
        Its guaranteed worst case on the nine-block set.
    J_truth : float or None
        Its ``J9`` measured on the twin's exact FRF (``None`` without a twin).
    J_model : float or None
        Its ``J9`` on the model (the predicted performance on recorded data).
    steps_model, steps_twin : StepMetrics or None
        Its step figures.
    tracks : bool
        Whether it passes the tracking test.
    caveat : str or None
        ``"no controller tracks z"`` or the robust-stability caveat; ``None`` when the rule
        was met in full.
    has_twin : bool
        Whether stability and tracking were checked on a twin.
    tie_rtol : float
        The relative tie tolerance the choice was made with (rule 4).
    """

    name: str
    reason: str
    J_wc_p9: float | None
    J_truth: float | None
    J_model: float | None
    steps_model: StepMetrics | None
    steps_twin: StepMetrics | None
    tracks: bool
    caveat: str | None
    has_twin: bool
    tie_rtol: float = TIE_RTOL


def _finite(x: float | None) -> bool:
    return x is not None and math.isfinite(x)


def eligibility(c: Candidate, *, has_twin: bool) -> dict[str, bool]:
    """Which tests of the rule a candidate passes.

    Parameters
    ----------
    c : Candidate
        The controller.
    has_twin : bool
        Whether the run has a twin (then stability and tracking on it are required).

    Returns
    -------
    dict
        ``robustly_stable``, ``stable_on_twin`` (True without a twin), ``tracks``.
    """
    rs = _finite(c.J_wc_p9) or _finite(c.J_wc_p4)
    st = (c.stable_on_twin is True) if has_twin else True
    tr = c.steps_model is not None and c.steps_model.tracks(TRACK_REL_TOL)
    if has_twin:
        tr = tr and c.steps_twin is not None and c.steps_twin.tracks(TRACK_REL_TOL)
    return {"robustly_stable": rs, "stable_on_twin": st, "tracks": bool(tr)}


def _key(c: Candidate) -> tuple[float, float, str]:
    p9 = c.J_wc_p9 if _finite(c.J_wc_p9) else math.inf
    p4 = c.J_wc_p4 if _finite(c.J_wc_p4) else math.inf
    return (float(p9), float(p4), c.name)  # type: ignore[arg-type]


def _best(pool: Sequence[Candidate], tie_rtol: float) -> Candidate:
    """Smallest ``J_WC(P9)`` up to ``tie_rtol``; a tie to the lowest order, then the name."""
    first = min(pool, key=_key)
    p9 = _key(first)[0]
    if not math.isfinite(p9):
        return first
    tied = [c for c in pool if _key(c)[0] <= p9 * (1 + tie_rtol)]
    return min(tied, key=lambda c: (c.order if c.order is not None else math.inf, c.name))


def recommend_controller(candidates: Sequence[Candidate], *, has_twin: bool,
                         tie_rtol: float = TIE_RTOL) -> Recommendation:
    """Pick the controller to deploy (the rule of the module docstring).

    Parameters
    ----------
    candidates : sequence of Candidate
        The graded controllers (at least one).
    has_twin : bool
        Whether the run has a twin: then stability and tracking on it are required and the
        measured ``J(truth)`` is reported.
    tie_rtol : float
        Relative tie tolerance of rule 4 (:func:`tie_tolerance` of the run's reduction accuracy).

    Returns
    -------
    Recommendation
        The choice, its reason, guarantee, performance, step figures and any caveat.

    Raises
    ------
    DataError
        For an empty list or duplicate names.

    Examples
    --------
    >>> from inferctl.design.step_metrics import StepMetrics
    >>> ok = StepMetrics(1.0, 10.0, 0.2, 0.05, 1.0, 5e-5)
    >>> low = StepMetrics(0.3, 0.0, float("inf"), float("inf"), 1.0, 5e-5)
    >>> cs = [Candidate("K9_RP", 9.0, None, 8.0, None, None, low, None),
    ...       Candidate("K4_RP", 40.0, 4.0, 38.0, None, None, ok, None)]
    >>> recommend_controller(cs, has_twin=False).name
    'K4_RP'
    """
    if not candidates:
        raise DataError("no controller to recommend: the candidate list is empty")
    if not (0.0 <= tie_rtol < 1.0):
        raise DataError(f"tie_rtol must lie in [0, 1), got {tie_rtol!r}")
    names = [c.name for c in candidates]
    if len(set(names)) != len(names):
        raise DataError(f"duplicate controller names among the candidates: {names}")
    flags = {c.name: eligibility(c, has_twin=has_twin) for c in candidates}
    where = "on the model and on the twin" if has_twin else "on the model"
    stable_where = ", stable on the twin" if has_twin else ""
    full = [c for c in candidates if all(flags[c.name].values())]
    safe = [c for c in candidates if flags[c.name]["robustly_stable"] and flags[c.name]["stable_on_twin"]]
    caveat: str | None
    if full:
        best, caveat = _best(full, tie_rtol), None
        reason = (f"{best.name} has the smallest guaranteed worst case J_WC(P9) (ties within "
                  f"{100 * tie_rtol:g} % to the lowest order) among the controllers that are "
                  f"robustly stable on the validated model set{stable_where} and track z (final "
                  f"value within 1 % of the step {where}).")
    elif safe:
        best, caveat = _best(safe, tie_rtol), NO_TRACKING
        reason = (f"{best.name} has the smallest guaranteed worst case J_WC(P9) among the robustly "
                  f"stable controllers{stable_where}, but {NO_TRACKING}: its final value misses "
                  f"the step by more than 1 % {where}.")
    else:
        best = _best(candidates, tie_rtol)
        caveat = ("no controller is robustly stable on the validated model set"
                  + (" and stable on the twin" if has_twin else ""))
        reason = f"{best.name} has the smallest J_WC(P9), but {caveat}: do not deploy without a new design."
    return Recommendation(best.name, reason, best.J_wc_p9, best.J_truth if has_twin else None,
                          best.J_model, best.steps_model, best.steps_twin,
                          flags[best.name]["tracks"], caveat, has_twin, float(tie_rtol))
