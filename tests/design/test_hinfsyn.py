"""H-infinity synthesis (thesis App. A) against slycot SB10AD/SB10DD, closed forms and its own re-check."""

import math

import control
import numpy as np
import pytest

from helpers import random_plant
from inferctl.design.hinfsyn import hinfsyn, hinfsyn_gamma
from inferctl.design.loopshaping import loop_shaping_plant, ncf_synthesis
from inferctl.errors import AssumptionError, ConvergenceError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm


def _slycot_verified(slycot, args, P, dico="C"):
    """SB10AD/SB10DD gamma if its own controller achieves it (stable closed loop, norm <= gamma)."""
    A, B, C, D, n, m1, m2, p1, p2 = args
    try:
        if dico == "C":
            out = slycot.sb10ad(n, m1 + m2, p1 + p2, m2, p2, 1e3, A, B, C, D, job=1, gtol=1e-9)
            g, K = out[0], control.ss(*out[1:5])
        else:
            return None
    except (ValueError, ArithmeticError):  # SLICOT reports failures as exceptions
        return None
    nr = hinf_norm(lft_lower(P, K))
    return g if nr.stable and nr.value <= g * (1 + 1e-5) else None


@pytest.mark.oracle
def test_gamma_matches_slycot_sb10ad_random_plants():
    slycot = pytest.importorskip("slycot")
    rng = np.random.default_rng(0)
    worst, n_verified, n_agree, worst_agree = 0.0, 0, 0, 0.0
    for _ in range(240):
        P, args = random_plant(rng)
        r = hinfsyn(P, gamma_rel_tol=1e-6)
        # our result re-checked independently: stable closed loop with norm <= gamma
        assert r.closed_loop_norm <= r.gamma * (1 + 1e-6)
        assert np.all(np.real(r.closed_loop_poles) < 0)
        g = _slycot_verified(slycot, args, P)
        if g is None:
            continue  # SB10AD's bisection stopped at a controller that fails its own level
        n_verified += 1
        # one-sided everywhere: ours is never worse than a level SB10AD's own controller achieves
        worst = max(worst, (r.gamma - g) / g)
        rel = abs(r.gamma - g) / g
        if rel < 1e-4:
            n_agree += 1
            worst_agree = max(worst_agree, rel)
    print(f"verified {n_verified}, agree {n_agree}, worst agreeing rel diff {worst_agree:.2e}")
    # how many SB10AD controllers pass their own level depends on SB10AD's rounding: 57 under the
    # default OpenBLAS kernel, 52 under OPENBLAS_CORETYPE=Sandybridge (2026-12-25; the former 62
    # counted some whose true closed-loop norm exceeds their gamma by more than 1e-5, stiff closed
    # loops evaluated with 1e-4 errors).  The bound only keeps the comparison from being vacuous:
    # at least 40 of the 240 plants (the sample of the agreement fraction below)
    assert n_verified >= 40
    assert worst < 1e-4
    # where SB10AD stops higher, its bisection stopped early (gamma 67 vs ours 3.07, whose
    # controller passes the independent re-check above); they are a small minority
    assert n_agree >= 0.85 * n_verified


def test_d22_nonzero_loop_shift_and_gamma_bracket():
    rng = np.random.default_rng(5)
    for _ in range(40):
        P, _ = random_plant(rng, d22=True)
        r = hinfsyn(P, gamma_rel_tol=1e-5)
        assert r.closed_loop_norm <= r.gamma * (1 + 1e-6)
        assert r.gamma_lower <= r.gamma
        # just below the lower bracket the problem is infeasible (Thm A.1), above it feasible
        if r.gamma_lower > 0 and r.gamma / r.gamma_lower < 1 + 1e-4:
            assert not hinfsyn_gamma(P, r.gamma_lower * (1 - 1e-3)).feasible


def test_discrete_via_bilinear_matches_continuous_equivalent():
    rng = np.random.default_rng(7)
    for _ in range(20):
        Pc, _ = random_plant(rng)
        # stable-ish discretization of the same plant (zero-order hold), then synthesize in z
        Pd = GeneralizedPlant(control.c2d(Pc.sys, 0.05), n_u=Pc.n_u, n_y=Pc.n_y)
        r = hinfsyn(Pd, gamma_rel_tol=1e-6)
        assert r.controller.dt == pytest.approx(0.05)
        cl = lft_lower(Pd, r.controller)
        nr = hinf_norm(cl)
        assert nr.stable and nr.value <= r.gamma * (1 + 1e-6)
        assert np.all(np.abs(r.closed_loop_poles) < 1)


def test_four_block_closed_form_integrator():
    # G = 1/s: X = Z = 1 solve the NCF AREs, so gamma_opt = sqrt(1 + rho(XZ)) = sqrt(2) (eq. 3.6)
    G = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]])
    r = hinfsyn(loop_shaping_plant(G), gamma_rel_tol=1e-8)
    assert r.gamma == pytest.approx(math.sqrt(2), rel=1e-7)
    assert r.closed_loop_norm == pytest.approx(math.sqrt(2), rel=1e-6)
    ls = ncf_synthesis(G)
    assert ls.gamma_opt == pytest.approx(math.sqrt(2), rel=1e-14)


def _assumption(condition, **blocks):
    one, zero = np.ones((1, 1)), np.zeros((1, 1))
    base = {"A": -one, "B1": one, "B2": one, "C1": one, "C2": one, "D11": zero, "D12": one,
            "D21": one, "D22": zero}
    base.update(blocks)
    P = GeneralizedPlant.from_blocks(**base)
    with pytest.raises(AssumptionError) as ei:
        hinfsyn(P)
    assert ei.value.condition == condition
    return str(ei.value)


def test_assumption_errors_name_the_condition():
    A2 = np.diag([1.0, -1.0])
    _assumption("stabilizable", A=A2, B1=np.ones((2, 1)), B2=np.array([[0.0], [1.0]]),
                C1=np.ones((1, 2)), C2=np.ones((1, 2)))
    _assumption("detectable", A=A2, B1=np.ones((2, 1)), B2=np.ones((2, 1)),
                C1=np.ones((1, 2)), C2=np.array([[0.0, 1.0]]))
    _assumption("rank D12", D12=np.zeros((1, 1)))
    _assumption("rank D21", D21=np.zeros((1, 1)))
    # P12 = 1 - 1/(s+1) = s/(s+1): zero at omega = 0
    msg = _assumption("imaginary-axis zeros P12", C1=-np.ones((1, 1)))
    assert "omega = 0" in msg
    # P21 = 1 - 1/(s+1): zero at omega = 0
    _assumption("imaginary-axis zeros P21", C2=-np.ones((1, 1)))
    # P12 = (s^2 + 4)/(s^2 + s + 1): zeros at +-2j, reported at 2 rad/s
    P12 = control.ss(control.tf([1, 0, 4], [1, 1, 1]))
    A, B, C, D = (np.asarray(M) for M in (P12.A, P12.B, P12.C, P12.D))
    msg = _assumption("imaginary-axis zeros P12", A=A, B1=np.ones((2, 1)), B2=B, C1=C,
                      C2=np.ones((1, 2)), D12=D)
    assert "omega = 2 rad/s" in msg


def test_bounded_failures_raise_convergence_error():
    G = control.ss(control.tf([1], [1, 0.1, 1]))
    P = loop_shaping_plant(G)
    with pytest.raises(ConvergenceError, match="feasibility tests"):
        hinfsyn(P, max_iter=3)
    # gamma_opt of this four-block problem is > 1 (it always is, eq. 3.6), so gamma_max = 1
    # cannot be reached: the upward search stops there and says so
    with pytest.raises(ConvergenceError, match="gamma_max"):
        hinfsyn(P, gamma_max=1.0)


def test_suboptimal_returns_controller_at_scaled_gamma():
    G = control.ss(control.tf([1, 2], [1, 0.2, 4]))
    P = loop_shaping_plant(G)
    r1 = hinfsyn(P, gamma_rel_tol=1e-6)
    r2 = hinfsyn(P, gamma_rel_tol=1e-6, suboptimal=1.2)
    assert r2.gamma == pytest.approx(1.2 * r1.gamma, rel=1e-12)
    assert r1.closed_loop_norm <= r2.closed_loop_norm * (1 + 1e-9) <= r2.gamma * (1 + 1e-9)
