"""H-infinity suboptimal synthesis with gamma bisection (thesis App. A, Thm A.1).

:func:`hinfsyn` runs three named steps on the normalized plant of
:mod:`inferctl.design.hinf_plant` (continuous equivalent, loop shift, ``D12``/``D21`` scaling,
assumption checks), using the fixed-gamma test of :mod:`inferctl.design.hinf_gamma`:

1. :func:`_bracket`: an infeasible ``gamma_lower`` and a feasible ``gamma_upper``.  Upward from
   a first level by factors of 4; if the first level is feasible, downward by factors of 4 until
   a level is infeasible or a *proven* lower bound is reached (the sampled Parrott bound of
   :func:`inferctl.design.hinf_plant.gamma_lower_bound`).  Only when ``P12`` and ``P21`` are
   square, where ``gamma_opt = 0`` is possible (the "exact solution" case, App. A Remark 1),
   does a bracket floor relative to the plant scale stop the downward search.
2. :func:`_bisect`: bisection in log scale until ``gamma_upper / gamma_lower - 1 <= tol``.
3. :func:`_controller_with_recheck`: the central controller at ``suboptimal * gamma_upper``,
   its closed loop re-checked independently (stability and
   :func:`~inferctl.lti.norms.hinf_norm`), first computed in the canonical state coordinates
   of :func:`inferctl.design.hinf_canonical.canonical_coordinates`, then in the plant's own; on a
   numerical failure of both, gamma is raised in bounded steps (``1 + tol``, ``1 + 3 tol``,
   ``1 + 10 tol``, ...).

``gamma_lower`` is always a true bound: a level that the test found infeasible, the proven
Parrott bound, or 0 in the exact-solution case.  Discrete-time plants go through the
norm-preserving bilinear map, so ``F_l(P_d, K_d)`` is the image of ``F_l(P_c, K_c)``: same
stability, same H-infinity norm, same optimal gamma.  The controller is returned for
``u = K y`` (the sign is inside ``P``), as in eq. (3.4), (3.12).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.hinf_gamma import controller_ss, feasibility_at
from inferctl.design.hinf_plant import (
    NormalizedPlant,
    check_assumptions,
    gamma_l,
    gamma_lower_bound,
    gamma_scale,
    is_square_problem,
    normalize,
)
from inferctl.errors import ConvergenceError, DataError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import NormResult, hinf_norm
from inferctl.lti.timebase import TimeBase

__all__ = ["GammaFeasibility", "HinfSynthesisResult", "hinfsyn", "hinfsyn_gamma"]

# Bracket floor of the gamma search in the square ("exact solution") case, relative to the plant
# scale of :func:`gamma_scale`.  Below about 1e-5 of that scale the central controller of an
# exact-solution problem (gamma_opt = 0, App. A Remark 1) has such large gains that its closed
# loop no longer re-checks to 1e-6; 1e-4 leaves a factor of 10 (measured on random square,
# minimum-phase P12 and P21 with the performance output scaled by 1e-3 .. 1e3).
_EXACT_FLOOR_RTOL = 1e-4
# Re-check bumps of gamma (relative to the bracket) after a numerical failure of the controller.
_BUMPS = (1.01, 1.1, 2.0, 4.0, 16.0, 1e2, 1e4, 1e6, 1e8)


# ----------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class GammaFeasibility:
    """Outcome of the feasibility test of Thm A.1 at one ``gamma``.

    Attributes
    ----------
    gamma : float
        Tested level.
    feasible : bool
        True if a stabilizing controller with ``||F_l(P, K)||_inf < gamma`` exists.
    reason : str
        ``""`` if feasible, else which condition failed: ``"gamma <= gamma_l"``,
        ``"X: imaginary-axis eigenvalues"``, ``"X: X1 singular"``, ``"X not >= 0"``, the same for
        ``Y``, or ``"rho(XY) >= gamma^2"``.
    controller : control.StateSpace or None
        Central controller (``Phi = 0`` in Thm A.1) in the plant's time base, for ``u = K y``.
    rho_xy : float
        Spectral radius of ``X_inf Y_inf`` (``nan`` if not computed).
    """

    gamma: float
    feasible: bool
    reason: str
    controller: control.StateSpace | None = None
    rho_xy: float = math.nan


@dataclass(frozen=True)
class HinfSynthesisResult:
    """Result of :func:`hinfsyn`.

    Attributes
    ----------
    controller : control.StateSpace
        Central controller for ``u = K y``, same time base as the plant.
    gamma : float
        Level the controller was computed at (upper bracket times ``suboptimal``, raised by
        the re-check bumps if any).
    gamma_lower : float
        A true lower bound on ``gamma_opt``: the largest level found infeasible, the proven
        Parrott bound, or 0 in the exact-solution case.
    closed_loop_norm : float
        ``||F_l(P, K)||_inf`` recomputed independently with :func:`~inferctl.lti.norms.hinf_norm`.
    closed_loop_poles : ndarray
        Poles of ``F_l(P, K)`` (s-plane or z-plane).
    iterations : tuple of (float, bool, str)
        Every tested ``(gamma, feasible, reason)`` in order.
    timebase : TimeBase
        Time base of plant and controller.
    """

    controller: control.StateSpace
    gamma: float
    gamma_lower: float
    closed_loop_norm: float
    closed_loop_poles: NDArray[np.complex128]
    iterations: tuple[tuple[float, bool, str], ...]
    timebase: TimeBase = field(repr=False)


# ----------------------------------------------------------------------------- fixed gamma
def hinfsyn_gamma(P: GeneralizedPlant, gamma: float, *, check: bool = True) -> GammaFeasibility:
    """Feasibility at a fixed ``gamma`` (Thm A.1, 1(a)-(b)) and the central controller (Phi = 0).

    The test is monotone in ``gamma``: ``X, Y >= 0`` is judged against each Riccati solution's
    data-scaled round-off (:func:`inferctl.lti.riccati.psd_within_roundoff`), in the canonical
    state coordinates of :func:`inferctl.design.hinf_canonical.canonical_coordinates`, so the
    verdict does not depend on the realization of ``P``.  The controller is the one computed in
    those coordinates unless (with ``check``) its closed loop with ``P`` fails the re-check of
    :func:`hinfsyn` (stable, norm ``<= gamma (1 + 1e-6)``) and the one computed in the plant's
    own coordinates passes it.

    Parameters
    ----------
    P : GeneralizedPlant
        Generalized plant (continuous or discrete).
    gamma : float
        Level to test, ``> 0``.
    check : bool
        Check Assumptions 1, 5, 6 of App. A first (raises :class:`AssumptionError`), and
        re-check the controller's closed loop (one :func:`~inferctl.lti.norms.hinf_norm`; a
        second one and a second controller if the first fails).  The verdict is the same
        either way.

    Returns
    -------
    GammaFeasibility
        Verdict, failed condition and (if feasible) the central controller.

    Raises
    ------
    DataError
        If ``gamma`` is not a finite positive number.
    AssumptionError
        A violated assumption (see :func:`hinfsyn`).
    """
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 0):
        raise DataError(f"gamma must be a finite number > 0, got {gamma!r}")
    N = normalize(P)
    if check:
        check_assumptions(N)
    ok, reason, rho, K = feasibility_at(N, float(gamma), want_controller=True)
    ctrl = controller_ss(N, K) if ok and K is not None else None
    if check and ctrl is not None and _closed_loop_check(P, ctrl, float(gamma))[0]:
        # round-off of the canonical realization spoilt the closed loop: the plant's own one
        ok2, _, _, K2 = feasibility_at(N, float(gamma), want_controller=True, own_coordinates=True)
        if ok2 and K2 is not None:
            ctrl2 = controller_ss(N, K2)
            if not _closed_loop_check(P, ctrl2, float(gamma))[0]:
                ctrl = ctrl2
    return GammaFeasibility(float(gamma), ok, reason, ctrl, rho)


# ----------------------------------------------------------------------------- search steps
class _Tester:
    """Counts and records feasibility tests (bounded by ``max_iter``)."""

    def __init__(self, N: NormalizedPlant, max_iter: int) -> None:
        self.N = N
        self.max_iter = max_iter
        self.trace: list[tuple[float, bool, str]] = []

    def __call__(self, g: float) -> bool:
        if len(self.trace) >= self.max_iter:
            raise ConvergenceError(
                f"hinfsyn: {self.max_iter} feasibility tests used up; tested gammas "
                f"{[f'{t[0]:.6g}: {t[1]}' for t in self.trace[-8:]]} (last 8)")
        ok, reason, _, _ = feasibility_at(self.N, g, want_controller=False)
        self.trace.append((g, ok, reason))
        return ok


@dataclass(frozen=True)
class _Bracket:
    lo: float  # a true lower bound (tested infeasible, proven, or 0)
    hi: float  # tested feasible
    exact: bool  # gamma_opt below the bracket floor (square problem): do not bisect


def _bracket(test: Callable[[float], bool], N: NormalizedPlant, gamma_max: float | None) -> _Bracket:
    """Step 1: a feasible upper and a truly infeasible lower level."""
    gl = gamma_l(N)
    scale = gamma_scale(N)
    floor = _EXACT_FLOOR_RTOL * scale
    # a gamma_l below the floor (e.g. the round-off D11 of the bilinear map, ~1e-18) gives no
    # usable first guess and is treated as 0
    no_lower = gl <= floor
    g0 = 1.0 if no_lower else 2.0 * gl
    if floor == 0.0:
        floor = _EXACT_FLOOR_RTOL * g0
    gmax = g0 * 1e12 if gamma_max is None else float(gamma_max)
    if gmax <= gl:
        raise ConvergenceError(f"hinfsyn: gamma_max = {gmax:.6g} <= gamma_l = {gl:.6g} of Thm A.1; "
                               "no controller can reach it")
    g0 = min(g0, gmax)
    if not test(g0):
        return _search_up(test, g0, gmax)
    if is_square_problem(N) and no_lower:
        return _search_down_square(test, g0, floor, gl)
    return _search_down(test, g0, gamma_lower_bound(N), floor)


def _search_up(test: Callable[[float], bool], g0: float, gmax: float) -> _Bracket:
    lo = g = g0
    while True:
        if g >= gmax:
            raise ConvergenceError(
                f"hinfsyn: no feasible gamma found up to gamma_max = {gmax:.6g} (largest "
                f"infeasible level {lo:.6g}); check the weights or raise gamma_max")
        g = min(4.0 * g, gmax)
        if test(g):
            return _Bracket(lo, g, exact=False)
        lo = g


def _search_down_square(test: Callable[[float], bool], hi: float, floor: float, gl: float) -> _Bracket:
    """Square ``P12``, ``P21``: ``gamma_opt`` may be 0 (App. A Remark 1); stop at the floor."""
    if floor >= hi:
        return _Bracket(gl, hi, exact=True)
    if test(floor):
        # gamma_opt is below the floor, typically 0; levels below are not resolved (the central
        # controller's gains grow without bound as gamma -> 0)
        return _Bracket(gl, floor, exact=True)
    return _Bracket(floor, hi, exact=False)


def _search_down(test: Callable[[float], bool], hi: float, lower_bound: float, floor: float) -> _Bracket:
    """Non-square problem: go down by factors of 4 to an infeasible level or the proven bound.

    ``lower_bound`` is the sampled Parrott bound (every level at or below it is infeasible).  If
    it is 0 (``P11`` vanishes at the sampled frequencies, so ``gamma_opt`` may be 0), the
    search stops at the bracket ``floor`` as in the square case.
    """
    while True:
        g = hi / 4.0
        if g <= lower_bound:
            return _Bracket(lower_bound, hi, exact=False)
        if lower_bound == 0.0 and g < floor:
            return _Bracket(0.0, hi, exact=True)
        if not test(g):
            return _Bracket(g, hi, exact=False)
        hi = g


def _bisect(test: Callable[[float], bool], br: _Bracket, rel_tol: float) -> _Bracket:
    """Step 2: bisection in log scale (none in the exact-solution case)."""
    lo, hi = br.lo, br.hi
    if br.exact:
        return br
    if lo <= 0.0:  # cannot happen outside the exact case; kept as a guard for the log scale
        lo = hi * 1e-12
    while hi / lo - 1.0 > rel_tol:
        g = math.sqrt(lo * hi)
        if test(g):
            hi = g
        else:
            lo = g
    return _Bracket(lo if br.lo > 0.0 else br.lo, hi, exact=False)


def _controller_with_recheck(
    P: GeneralizedPlant, N: NormalizedPlant, br: _Bracket, trace: list[tuple[float, bool, str]],
    *, rel_tol: float, suboptimal: float, check: bool,
) -> HinfSynthesisResult:
    """Step 3: central controller at ``suboptimal * hi``, re-checked; bounded gamma bumps."""
    bumps = (1.0, 1.0 + rel_tol, 1.0 + 3.0 * rel_tol, 1.0 + 10.0 * rel_tol, 1.0 + 100.0 * rel_tol,
             *_BUMPS)
    for bump in bumps:
        gamma = br.hi * suboptimal * bump
        # the central controller computed in the canonical coordinates, then in the plant's own
        for own in (False, True):
            ok, reason, _, Kn = feasibility_at(N, gamma, want_controller=True, own_coordinates=own)
            trace.append((gamma, ok, reason))
            if not ok or Kn is None:
                continue
            verdict, result = _recheck(P, controller_ss(N, Kn), gamma, br.lo, trace, check=check)
            if result is not None:
                return result
            trace[-1] = (gamma, False, verdict)
    raise ConvergenceError(
        f"hinfsyn: bisection bracket [{br.lo:.6g}, {br.hi:.6g}] but the controller failed its "
        f"re-check at every gamma up to {trace[-1][0]:.6g} (last: {trace[-1][2]}); the problem "
        "is numerically ill-conditioned near the optimum: try suboptimal=1.1 or rescale the plant")


def _closed_loop_check(
    P: GeneralizedPlant, K: control.StateSpace, gamma: float,
) -> tuple[str, NormResult | None, NDArray[np.complex128]]:
    """Re-check ``F_l(P, K)``: ``""`` if stable with norm ``<= gamma (1 + 1e-6)``, else why not."""
    cl = lft_lower(P, K)
    assert isinstance(cl, control.StateSpace)
    poles = np.linalg.eigvals(np.asarray(cl.A)) if cl.nstates else np.zeros(0, complex)
    try:
        nr = hinf_norm(cl)
    except (ConvergenceError, np.linalg.LinAlgError, ValueError) as exc:
        # a near-optimal controller can make the closed loop too ill-conditioned for the
        # norm computation: count it as a failed re-check
        return f"re-check failed: norm computation ({exc})", None, poles
    if nr.stable and nr.value <= gamma * (1.0 + 1e-6):
        return "", nr, poles
    return ("re-check failed: closed loop unstable" if not nr.stable
            else f"re-check failed: ||F_l(P,K)|| = {nr.value:.6g} > gamma"), nr, poles


def _recheck(
    P: GeneralizedPlant, K: control.StateSpace, gamma: float, lo: float,
    trace: list[tuple[float, bool, str]], *, check: bool,
) -> tuple[str, HinfSynthesisResult | None]:
    """Re-check the closed loop of ``P`` and ``K``: stable and norm ``<= gamma``."""
    verdict, nr, poles = _closed_loop_check(P, K, gamma)
    if nr is not None and (not check or not verdict):
        return "", HinfSynthesisResult(K, gamma, lo, nr.value, poles, tuple(trace), P.timebase)
    return verdict, None


# ----------------------------------------------------------------------------- synthesis
def hinfsyn(
    P: GeneralizedPlant,
    *,
    gamma_rel_tol: float = 1e-4,
    gamma_max: float | None = None,
    max_iter: int = 200,
    suboptimal: float = 1.0,
    check: bool = True,
) -> HinfSynthesisResult:
    """Near-optimal H-infinity controller by bisection on gamma (thesis App. A, Thm A.1).

    Parameters
    ----------
    P : GeneralizedPlant
        Generalized plant ``[w; u] -> [z; y]`` (eq. (A.2)), continuous or discrete time.
    gamma_rel_tol : float
        Relative width of the final bracket, ``gamma_upper / gamma_lower - 1``.
    gamma_max : float, optional
        Largest level tried by the upward search (default: ``1e12`` times the first guess).
    max_iter : int
        Bound on the number of feasibility tests (bracketing and bisection together).
    suboptimal : float
        ``>= 1``; the controller is computed at ``suboptimal * gamma_upper`` (better conditioned).
    check : bool
        Check the assumptions up front and re-check the result: closed loop stable and
        ``||F_l(P, K)||_inf <= gamma``; on a numerical failure gamma is raised slightly
        (bounded: at most 11 times, up to 1e8 x) before giving up.

    Returns
    -------
    HinfSynthesisResult
        Controller, gamma, a true ``gamma_lower``, the re-checked norm and the search trace.

    Raises
    ------
    DataError
        Bad options.
    ShapeError
        An empty channel (``w``, ``u``, ``z`` or ``y``).
    AssumptionError
        Violated assumption: ``"stabilizable"``, ``"detectable"``, ``"rank D12"``, ``"rank D21"``,
        ``"imaginary-axis zeros P12"``, ``"imaginary-axis zeros P21"``.
    ConvergenceError
        No feasible gamma up to ``gamma_max`` or within ``max_iter`` tests; the message gives the
        bracket and the tested levels.

    Notes
    -----
    In the square case (``P12``, ``P21`` square, ``gamma_l = 0``) ``gamma_opt`` can be 0: the
    "exact solution" case of App. A Remark 1 (no right-half-plane zeros).  If the first level
    is feasible, the search looks down to a bracket floor ``1e-4 * s`` (``s`` a lower bound on
    ``||P11||_L-infinity`` of the normalized plant, unit-independent); if the floor is
    feasible the controller is returned there with ``gamma_lower = 0``.  In every other case
    the search bisects down to a truly infeasible level.

    Examples
    --------
    ``x' = x + w1 + u, z = [x; u], y = x + w2`` has ``gamma_opt = 1 + sqrt(3)`` (closed form of
    the two Riccati equations, see tests/design/test_hinfsyn_textbook.py):

    >>> import numpy as np
    >>> P = GeneralizedPlant.from_blocks(
    ...     A=np.array([[1.0]]), B1=np.array([[1.0, 0.0]]), B2=np.array([[1.0]]),
    ...     C1=np.array([[1.0], [0.0]]), C2=np.array([[1.0]]), D11=np.zeros((2, 2)),
    ...     D12=np.array([[0.0], [1.0]]), D21=np.array([[0.0, 1.0]]), D22=np.zeros((1, 1)))
    >>> r = hinfsyn(P, gamma_rel_tol=1e-8)
    >>> round(r.gamma, 6), r.gamma_lower < 1 + 3 ** 0.5 <= r.gamma
    (2.732051, True)
    """
    if not (gamma_rel_tol > 0 and math.isfinite(gamma_rel_tol)):
        raise DataError(f"gamma_rel_tol must be > 0, got {gamma_rel_tol!r}")
    if not (suboptimal >= 1.0 and math.isfinite(suboptimal)):
        raise DataError(f"suboptimal must be >= 1, got {suboptimal!r}")
    N = normalize(P)
    if check:
        check_assumptions(N)
    test = _Tester(N, max_iter)
    br = _bisect(test, _bracket(test, N, gamma_max), gamma_rel_tol)
    return _controller_with_recheck(P, N, br, test.trace, rel_tol=gamma_rel_tol,
                                    suboptimal=suboptimal, check=check)
