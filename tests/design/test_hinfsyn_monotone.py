"""hinfsyn regressions (issue 7): a monotone fixed-gamma test, a true gamma_lower, no early stop.

References:
* the DC-servo S/KS problem of RobustAndOptimalControl.jl's H-infinity tutorial / examples
  (``G = 11.2 / ((s + 0.12)(s + 1e-5))``, ``WS = (s/M + wB)/(s + wB A)`` with ``M = 1.5``,
  ``wB = 20``, ``A = 1e-8``, ``WU = 1``): an independent controller at ``gamma = 4.464`` achieves
  ``||F_l(P, K)||_inf = 4.4640`` (re-checked with hinf_norm), so ``gamma_opt <= 4.464``;
* a fixed-gamma bisection with :func:`hinfsyn_gamma` (Thm A.1 at each level) as the oracle for
  the returned gamma, on random plants with weights of DC gain up to 1e6 (hypothesis,
  derandomized profile of tests/conftest.py).
"""

import math
from itertools import pairwise

import control
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.design.hinfsyn import hinfsyn, hinfsyn_gamma
from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm


def _dc_servo():
    s = control.tf("s")
    G = 11.2 / ((s + 0.12) * (s + 1e-5))
    M, wB, A = 1.5, 20.0, 1e-8
    return mixed_sensitivity_plant(G, W1=(s / M + wB) / (s + wB * A), W2=1.0)


def test_dc_servo_feasibility_is_monotone_and_gamma_optimal():
    P = _dc_servo()
    grid = np.linspace(4.4625, 4.49, 120)
    feas = [hinfsyn_gamma(P, float(g)).feasible for g in grid]
    flips = sum(a != b for a, b in pairwise(feas))
    assert flips <= 1  # was 7 and more with the absolute X, Y >= 0 threshold
    assert feas[-1] and not feas[0]
    # an independent controller reaches 4.4640 (hinf_norm re-check of the central controller)
    K = hinfsyn_gamma(P, 4.464).controller
    nr = hinf_norm(lft_lower(P, K))
    assert nr.stable and nr.value <= 4.464
    r = hinfsyn(P, gamma_rel_tol=1e-4)
    assert r.gamma <= 4.464  # was 4.4791 (and a gamma_lower of 4.4787 that was not a bound)
    assert not hinfsyn_gamma(P, r.gamma_lower).feasible
    assert r.gamma / r.gamma_lower - 1 <= 1e-4 * (1 + 1e-9)


def _bisect_reference(P, lo, hi, rel_tol):
    """Fixed-gamma bisection (Thm A.1 at each level), independent of hinfsyn's search."""
    while hi / lo - 1 > rel_tol:
        g = math.sqrt(lo * hi)
        if hinfsyn_gamma(P, g, check=False).feasible:
            hi = g
        else:
            lo = g
    return lo, hi


@settings(max_examples=25)
@given(
    seed=st.integers(0, 2**31 - 1),
    log_dc=st.floats(0.0, 6.0),
    wb=st.floats(0.5, 20.0),
    unstable=st.booleans(),
)
def test_random_mixed_sensitivity_gamma_equals_fixed_gamma_bisection(seed, log_dc, wb, unstable):
    rng = np.random.default_rng(seed)
    # second-order plant (one pole unstable or not), S weight of DC gain 10**log_dc (up to 1e6),
    # a proper KS weight with a roll-off
    p1, p2 = rng.uniform(0.1, 5.0, 2)
    G = control.tf([rng.uniform(0.5, 20.0)], np.polymul([1, -p1 if unstable else p1], [1, p2]))
    M = rng.uniform(1.2, 3.0)
    dc = 10.0**log_dc
    W1 = control.tf([1 / M, wb], [1, wb / dc])  # |W1(0)| = dc, |W1(inf)| = 1/M
    W2 = control.tf([1.0, wb / 10.0], [0.01, 10.0 * wb]) * rng.uniform(0.05, 2.0)
    P = mixed_sensitivity_plant(G, W1=W1, W2=W2)
    tol = 1e-4
    r = hinfsyn(P, gamma_rel_tol=tol)
    # gamma_lower is a true (infeasible) level, and the bracket has the requested width
    assert r.gamma_lower > 0
    assert not hinfsyn_gamma(P, r.gamma_lower, check=False).feasible
    assert r.gamma / r.gamma_lower - 1 <= tol * (1 + 1e-9)
    # the returned gamma equals an independent fixed-gamma bisection to the tolerance
    _, hi = _bisect_reference(P, r.gamma_lower / 8, r.gamma * 8, 1e-6)
    assert abs(r.gamma - hi) <= 2 * tol * hi
    assert r.closed_loop_norm <= r.gamma * (1 + 1e-6)
    # the fixed-gamma test is monotone on a fine grid around the optimum
    grid = hi * np.geomspace(0.98, 1.02, 41)
    feas = [hinfsyn_gamma(P, float(g), check=False).feasible for g in grid]
    assert sum(a != b for a, b in pairwise(feas)) <= 1
    assert feas[-1] and not feas[0]


def test_dc_servo_bracket_does_not_depend_on_the_units_of_the_states():
    # a diagonal state scaling is a similarity: same problem, same gamma_opt.  The bracket (a true
    # lower bound and the feasibility verdicts) is now the same for every realization; before, the
    # absolute X, Y >= 0 threshold gave gamma_lower = 4.6833 for one of these (a level that the
    # independent 4.464 controller beats).  gamma was raised by the re-check bumps (+0.1 .. 1 %)
    # while the central controller was formed from X, Y, Z; from the orthonormal Riccati bases
    # (descriptor form) it re-checks at the bracket: same gamma to the bisection tolerance.
    P = _dc_servo()
    r0 = hinfsyn(P)
    ref = r0.gamma_lower
    for scales in ((1e-3, 1.0, 1e3), (1e3, 1e-3, 1.0), (1.0, 1e4, 1e-4)):
        T = np.diag(scales)
        Ps = GeneralizedPlant(control.ss(np.linalg.solve(T, P.A @ T), np.linalg.solve(T, P.B),
                                         P.C @ T, P.D), n_u=P.n_u, n_y=P.n_y)
        r = hinfsyn(Ps)
        assert abs(r.gamma_lower - ref) <= 1e-4 * ref
        assert not hinfsyn_gamma(Ps, r.gamma_lower).feasible
        assert r.gamma <= 4.464
        assert abs(r.gamma / r0.gamma - 1.0) <= 4e-4
        assert r.closed_loop_norm <= r.gamma * (1 + 1e-6)
