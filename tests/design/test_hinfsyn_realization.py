"""hinfsyn does not depend on the realization of the plant it is given (state coordinates, units).

A state similarity ``x = T x'`` and a scaling of the control inputs ``u = Su u'`` and the
measurements ``y' = Sy y`` give the same H-infinity problem: every controller ``K`` of the
original plant is a controller ``Su^-1 K Sy^-1`` of the new one with the same closed loop
``w -> z`` (identity of the LFT), so ``gamma_opt`` and the central controller's closed-loop norm
at a fixed level are the same.  References: the synthesis on the original realization (itself
checked against slycot sb10ad, LMIs and closed forms in the other test_hinfsyn* files), and
the identity above.  Plants: the DC-servo S/KS problem of test_hinfsyn_monotone.py and random
S/KS problems built the same way (hypothesis, derandomized profile of tests/conftest.py).
"""

import functools

import control
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.design.hinfsyn import hinfsyn, hinfsyn_gamma
from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import hinf_norm

TOL = 1e-4


def _dc_servo():
    s = control.tf("s")
    G = 11.2 / ((s + 0.12) * (s + 1e-5))
    M, wB, A = 1.5, 20.0, 1e-8
    return mixed_sensitivity_plant(G, W1=(s / M + wB) / (s + wB * A), W2=1.0)


def _random_sks(seed, log_dc, wb, unstable):
    # the random S/KS plants of test_hinfsyn_monotone.py
    rng = np.random.default_rng(seed)
    p1, p2 = rng.uniform(0.1, 5.0, 2)
    G = control.tf([rng.uniform(0.5, 20.0)], np.polymul([1, -p1 if unstable else p1], [1, p2]))
    M = rng.uniform(1.2, 3.0)
    dc = 10.0**log_dc
    W1 = control.tf([1 / M, wb], [1, wb / dc])
    W2 = control.tf([1.0, wb / 10.0], [0.01, 10.0 * wb]) * rng.uniform(0.05, 2.0)
    return mixed_sensitivity_plant(G, W1=W1, W2=W2)


def _transformed(P, T, su, sy):
    """Realization ``(T^-1 A T, T^-1 B Si, So C T, So D Si)``: same problem, other coordinates."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.sys.A, P.sys.B, P.sys.C, P.sys.D))
    Si = np.diag(np.r_[np.ones(P.n_w), su])
    So = np.diag(np.r_[np.ones(P.n_z), sy])
    sys = control.ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, B @ Si), So @ C @ T, So @ D @ Si)
    return GeneralizedPlant(sys, n_u=P.n_u, n_y=P.n_y)


def _similarity(rng, n, log_cond):
    U, _ = np.linalg.qr(rng.normal(size=(n, n)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return U @ np.diag(np.geomspace(1.0, 10.0**log_cond, n)) @ V


@functools.cache
def _reference(plant_key):
    P = _dc_servo() if plant_key is None else _random_sks(*plant_key)
    r = hinfsyn(P, gamma_rel_tol=TOL)
    g_fixed = 1.5 * r.gamma
    K = hinfsyn_gamma(P, g_fixed).controller
    return P, r, g_fixed, hinf_norm(lft_lower(P, K)).value


def _signed_scaling(rng, n, log_cond):
    """Permuted diagonal ``T`` with random signs: what differs between python-control's builds."""
    d = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(0.0, log_cond, n)
    return np.diag(d)[:, rng.permutation(n)]


def _check_same_problem(plant_key, seed, log_cond, log_su, log_sy, *, dense=True):
    P, r0, g_fixed, n_fixed = _reference(plant_key)
    rng = np.random.default_rng(seed)
    n = P.sys.nstates
    T = _similarity(rng, n, log_cond) if dense else _signed_scaling(rng, n, log_cond)
    Pt = _transformed(P, T, np.array([10.0**log_su]), np.array([10.0**log_sy]))
    r = hinfsyn(Pt, gamma_rel_tol=TOL)
    cond = float(np.linalg.cond(T))
    # the bracket: both lower levels are truly infeasible for the other realization too, and
    # they agree to the bisection tolerance (a verdict at a level within round-off of
    # gamma_opt may move it by one bisection step)
    assert not hinfsyn_gamma(P, r.gamma_lower, check=False).feasible
    assert not hinfsyn_gamma(Pt, r0.gamma_lower, check=False).feasible
    assert abs(r.gamma_lower / r0.gamma_lower - 1.0) <= TOL * (1 + 1e-9), (r.gamma_lower, cond)
    # the returned controller meets its gamma on the transformed plant, and gamma is the same
    # to the bisection tolerance: one bisection step plus the re-check bumps 1 + tol, 1 + 3 tol.
    # Above cond(T) = 1e3 hinf_norm of the closed loop in the transformed realization itself
    # loses digits (1e-3 measured at cond(T) = 3e3), so the re-check may raise gamma further
    # (bounded bumps): only gamma_opt <= gamma is asserted there.
    nr = hinf_norm(lft_lower(Pt, r.controller))
    assert nr.stable and nr.value <= r.gamma * (1 + 1e-6)
    if cond <= 1e3:
        assert abs(r.gamma / r0.gamma - 1.0) <= 4.0 * TOL * (1 + 1e-9), (r.gamma, r0.gamma, cond)
    else:
        assert r.gamma >= r0.gamma_lower
    # at a fixed level the central controllers give the same closed-loop norm, both evaluated
    # on the original realization (``Su K' Sy`` is the controller of P): to 1e-6 for
    # cond(T) <= 1e3; beyond, the data of the transformed realization carry round-off
    # eps ||T^-1|| ||A|| ||T|| and the two agreed to 1e-5 at cond(T) = 2e3 (measured, 30 draws)
    Kt = hinfsyn_gamma(Pt, g_fixed).controller
    assert Kt is not None
    Kb = control.ss(Kt.A, Kt.B * 10.0**log_sy, 10.0**log_su * Kt.C, 10.0**(log_su + log_sy) * Kt.D)
    nt = hinf_norm(lft_lower(P, Kb)).value
    assert abs(nt / n_fixed - 1.0) <= 1e-6 * max(1.0, cond / 1e2), (nt, n_fixed, cond)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), log_cond=st.floats(0.0, 4.0),
       log_su=st.floats(-3.0, 3.0), log_sy=st.floats(-3.0, 3.0))
def test_dc_servo_gamma_and_controller_do_not_depend_on_the_realization(seed, log_cond, log_su, log_sy):
    # Diagonal state scalings and permutations only: the poles at -2e-7 and -1e-5 rad/s next to
    # ||A|| = 11 are resolved in a dense realization only to about eps ||A|| cond(T)^2 kappa,
    # i.e. a dense T of condition 1e2 already moves them by ~1e-4 relative in floating point:
    # a different plant at the bisection tolerance, not another realization of the same one.
    _check_same_problem(None, seed, log_cond, log_su, log_sy, dense=False)


@settings(max_examples=15, deadline=None)
@given(plant_seed=st.integers(0, 7), unstable=st.booleans(), seed=st.integers(0, 2**31 - 1),
       log_cond=st.floats(0.0, 4.0), log_su=st.floats(-3.0, 3.0), log_sy=st.floats(-3.0, 3.0))
def test_random_sks_gamma_and_controller_do_not_depend_on_the_realization(
        plant_seed, unstable, seed, log_cond, log_su, log_sy):
    rng = np.random.default_rng(1000 + plant_seed)
    key = (plant_seed, float(rng.uniform(0.0, 6.0)), float(rng.uniform(0.5, 20.0)), unstable)
    _check_same_problem(key, seed, log_cond, log_su, log_sy)


def test_dc_servo_slycot_and_python_control_realizations_agree():
    # The realization python-control builds without slycot is the slycot one under the signed
    # diagonal similarity T = diag(-1, -10, 10) (checked on both): the same problem.  On main the
    # two gave gamma = 4.46320 and 4.46767 (the re-check of the second failed at the bracket).
    # Whichever of the two P is here, T or T^-1 maps it to the other.
    P = _dc_servo()
    r0 = hinfsyn(P, gamma_rel_tol=TOL)
    assert r0.gamma <= 4.464  # an independent controller reaches 4.4640
    for T in (np.diag([-1.0, -10.0, 10.0]), np.diag([-1.0, -0.1, 0.1])):
        r = hinfsyn(_transformed(P, T, np.ones(1), np.ones(1)), gamma_rel_tol=TOL)
        assert abs(r.gamma / r0.gamma - 1.0) <= TOL * (1 + 1e-9)
        assert abs(r.gamma_lower / r0.gamma_lower - 1.0) <= TOL
        assert r.gamma <= 4.464
