"""hinfsyn (thesis App. A, Thm A.1) against closed-form optimal levels derived from textbook results.

Every reference value is derived in the comment above its test; nothing is copied from a table.
"""

import math
import time

import control
import numpy as np
import pytest

from inferctl.design.hinf_plant import gamma_scale, normalize
from inferctl.design.hinfsyn import hinfsyn, hinfsyn_gamma
from inferctl.design.loopshaping import loop_shaping_plant
from inferctl.errors import ConvergenceError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm


def _first_order(a):
    """x' = a x + w1 + u,  z = [x; u],  y = x + w2  (D12 = [0; 1], D21 = [0 1], D11 = 0)."""
    return GeneralizedPlant.from_blocks(
        A=np.array([[a]]), B1=np.array([[1.0, 0.0]]), B2=np.array([[1.0]]),
        C1=np.array([[1.0], [0.0]]), C2=np.array([[1.0]]), D11=np.zeros((2, 2)),
        D12=np.array([[0.0], [1.0]]), D21=np.array([[0.0, 1.0]]), D22=np.zeros((1, 1)))


def _assert_recheck(P, r):
    # the re-computed closed-loop norm of our controller, independently of the result object
    nr = hinf_norm(lft_lower(P, r.controller))
    assert nr.stable
    assert nr.value <= r.gamma * (1 + 1e-6)
    return nr.value


# Normalized-coprime-factor (four-block) problem, McFarlane & Glover (1990), Ch. 4; thesis eq. (3.6),
# (A.24): gamma_opt = (1 - ||[N M]||_H^2)^{-1/2} = sqrt(1 + rho(X Z)), X, Z the stabilizing
# solutions of the control / filter AREs of the normalized factors.  For G = 1/(s + a)
# (A = -a, B = C = 1, D = 0) both AREs read  -2 a X - X^2 + 1 = 0,  so X = Z = sqrt(a^2 + 1) - a
# and  gamma_opt = sqrt(1 + (sqrt(a^2 + 1) - a)^2);  a = 0 gives sqrt(2) for G = 1/s.
# Cross-check through the Gramians of [N M]: ||[N M]||_H^2 = rho(XZ) / (1 + rho(XZ)) (Glover &
# McFarlane 1989), which turns (1 - h^2)^{-1/2} into the same sqrt(1 + rho(XZ)).
@pytest.mark.parametrize("a", [0.0, 0.5, 2.0, -1.5])
def test_ncf_gamma_opt_first_order_closed_form(a):
    G = control.ss([[-a]], [[1.0]], [[1.0]], [[0.0]])
    X = math.sqrt(a * a + 1.0) - a
    want = math.sqrt(1.0 + X * X)
    P = loop_shaping_plant(G)
    r = hinfsyn(P, gamma_rel_tol=1e-8)
    assert r.gamma == pytest.approx(want, rel=1e-6)
    assert _assert_recheck(P, r) == pytest.approx(want, rel=1e-6)


# First-order output-feedback problem: x' = a x + w1 + u, z = [x; u], y = x + w2.  It meets the
# simplifying assumptions of Doyle, Glover, Khargonekar & Francis (1989), Thm 3 (D11 = 0,
# D12' [C1 D12] = [0 1], [B1; D21] D21' = [0; 1]), so with k = 1 - gamma^-2 the two AREs are
#   X:  2 a X - k X^2 + 1 = 0,   Y:  2 a Y - k Y^2 + 1 = 0   (B1 B1' = C1' C1 = B2 B2' = C2' C2 = 1),
# whose stabilizing roots (a - k X = -sqrt(a^2 + k) < 0) are X = Y = (a + sqrt(a^2 + k)) / k > 0.
# The coupling rho(XY) < gamma^2 is X < gamma.  At the optimum X = gamma:
#   k gamma - a = sqrt(a^2 + k)  =>  k gamma^2 - 2 a gamma - 1 = 0  =>  gamma^2 - 2 a gamma - 2 = 0
# (k gamma^2 = gamma^2 - 1), so gamma_opt = a + sqrt(a^2 + 2); the squaring is valid because
# k gamma - a = (a gamma + 1) / gamma > 0 (a^2 + 1 > |a| sqrt(a^2 + 2)).  a = 0: sqrt(2), the NCF
# value of 1/s above (for a = 0 the two problems coincide).  Stable and unstable a.
@pytest.mark.parametrize("a", [-3.0, -1.0, 0.0, 1.0, 2.5])
def test_first_order_riccati_closed_form(a):
    want = a + math.sqrt(a * a + 2.0)
    P = _first_order(a)
    r = hinfsyn(P, gamma_rel_tol=1e-7)
    assert r.gamma == pytest.approx(want, rel=1e-6)
    assert r.gamma_lower <= want <= r.gamma * (1 + 1e-12)
    assert _assert_recheck(P, r) == pytest.approx(want, rel=1e-6)
    # Thm A.1 on either side of the closed form
    assert hinfsyn_gamma(P, want * (1 + 1e-4)).feasible
    assert not hinfsyn_gamma(P, want * (1 - 1e-4)).feasible


def test_first_order_discrete_via_bilinear_keeps_gamma_opt():
    # The bilinear map z = (a + s)/(a - s) preserves H-infinity norms and stability (module
    # docstring of hinfsyn), so the Tustin image of the plant above has the same gamma_opt.
    a = 1.0
    Pc = _first_order(a)
    Pd = GeneralizedPlant(control.c2d(Pc.sys, 0.01, method="bilinear"), n_u=1, n_y=1)
    r = hinfsyn(Pd, gamma_rel_tol=1e-7)
    assert r.gamma == pytest.approx(a + math.sqrt(a * a + 2.0), rel=1e-5)
    _assert_recheck(Pd, r)


# "Exact solution" case, thesis App. A Remark 1: square P12, P21 without RHP zeros.  For a stable P
# every stable Q gives the stabilizing K = Q (I + P22 Q)^-1 and F_l(P, K) = P11 + P12 Q P21
# (Youla); Q = -P12^-1 P11 P21^-1 is stable and proper (P12, P21 biproper, minimum phase), so
# F_l = 0: gamma_opt = 0, not attained by the central controller of Thm A.1 (its gains grow as
# gamma -> 0).  hinfsyn must return a valid controller at the bracket floor 1e-4 * s (s: sampled
# ||P11||, hinf_plant.gamma_scale) with gamma_lower = gamma_l = 0 and the re-check passing.
def _exact_plant(scale_z):
    # P11 = 1/(s+1), P12 = 1 + 1/(s+1) = (s+2)/(s+1), P21 = 1 + 2/(s+1) = (s+3)/(s+1): zeros -2, -3
    return GeneralizedPlant.from_blocks(
        A=-np.ones((1, 1)), B1=np.ones((1, 1)), B2=np.ones((1, 1)), C1=scale_z * np.ones((1, 1)),
        C2=2.0 * np.ones((1, 1)), D11=np.zeros((1, 1)), D12=scale_z * np.ones((1, 1)),
        D21=np.ones((1, 1)), D22=np.zeros((1, 1)))


@pytest.mark.parametrize("scale_z", [1e-6, 1.0, 1e3])
def test_exact_solution_returns_controller_at_scaled_floor(scale_z):
    P = _exact_plant(scale_z)
    s = gamma_scale(normalize(P))
    # sampled ||P11|| of P11 = scale_z / (s + 1): its peak 1 * scale_z at omega = 0
    assert s == pytest.approx(scale_z, rel=1e-12)
    r = hinfsyn(P)
    assert r.gamma_lower == 0.0
    assert 0.0 < r.gamma <= 1e-3 * scale_z  # 1e-4 * s, or a few re-check bumps above it
    assert r.closed_loop_norm <= r.gamma * (1 + 1e-6)
    _assert_recheck(P, r)
    assert len(r.iterations) < 20  # no bisection in the numerical noise below the floor


def test_exact_solution_random_square_minimum_phase_plants():
    rng = np.random.default_rng(11)
    done = 0
    while done < 25:
        n, m1, p1 = int(rng.integers(1, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
        m2, p2 = p1, m1  # square P12 (p1 x m2) and P21 (p2 x m1)
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.2, 2.0)) * np.eye(n)  # stable P
        B = rng.standard_normal((n, m1 + m2))
        C = rng.standard_normal((p1 + p2, n))
        D = rng.standard_normal((p1 + p2, m1 + m2))
        D[p1:, m1:] = 0.0
        # zeros of the biproper square blocks: eig(A - B D^-1 C); keep minimum-phase draws only
        z12 = np.linalg.eigvals(A - B[:, m1:] @ np.linalg.solve(D[:p1, m1:], C[:p1]))
        z21 = np.linalg.eigvals(A - B[:, :m1] @ np.linalg.solve(D[p1:, :m1], C[p1:]))
        if np.any(z12.real > -1e-3) or np.any(z21.real > -1e-3):
            continue
        P = GeneralizedPlant(control.ss(A, B, C, D), n_u=m2, n_y=p2)
        r = hinfsyn(P)
        s = gamma_scale(normalize(P))
        assert r.gamma_lower == 0.0
        assert 0.0 < r.gamma <= 1e-2 * s
        _assert_recheck(P, r)
        done += 1


def test_infeasible_gamma_max_raises_convergence_error_quickly():
    # gamma_opt = 1 + sqrt(3) for a = 1 (closed form above): gamma_max below it cannot be reached
    P = _first_order(1.0)
    t0 = time.perf_counter()
    with pytest.raises(ConvergenceError, match="gamma_max"):
        hinfsyn(P, gamma_max=2.0)
    with pytest.raises(ConvergenceError, match="feasibility tests"):
        hinfsyn(P, gamma_rel_tol=1e-12, max_iter=10)
    assert time.perf_counter() - t0 < 10.0
