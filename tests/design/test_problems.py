"""Four/nine-block generalized plants (eq. 3.4, 3.12, 4.20) and the J criteria (eq. 3.5, 3.14)."""

import control
import numpy as np
import pytest

from inferctl.design import criteria as cr
from inferctl.design import problems as pr
from inferctl.design.kexp import design_kexp
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.lft import internal_stability, lft_lower

TWO_PI = 2 * np.pi


def two_mass(dt=None):
    """Two masses, spring k (35 Hz mode), soft suspension; force on mass 1, y = x1, z = x2."""
    m, k, ks = 0.5, (TWO_PI * 35) ** 2 * 0.25, (TWO_PI * 5) ** 2
    c, cs = 2 * 0.02 * np.sqrt(k * 0.25), 0.5
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1
    A[2] = [-(k + ks / 2) / m, k / m, -(c + cs / 2) / m, c / m]
    A[3] = [k / m, -(k + ks / 2) / m, c / m, -(c + cs / 2) / m]
    G = control.ss(A, [[0], [0], [1 / m], [0]], [[0, 1, 0, 0], [1, 0, 0, 0]], np.zeros((2, 1)))
    return G if dt is None else control.sample_system(G, dt, method="zoh")


def _fr(sys, pts):
    return np.moveaxis(np.asarray(sys(pts, squeeze=False)), -1, 0)


_EPS = np.finfo(float).eps


def _fr_err(sys, pts):
    """First-order bound on the rounding error of ``_fr(sys, pts)`` per point (every entry).

    H(z) = C (zI - A)^-1 B + D is evaluated by a backward-stable solve, and the realization
    itself was built (series, feedback, LFT) with entries exact to ~eps ||A||.  Either perturbs
    (zI - A) by ~n eps ||zI - A|| or eps ||A||, so
    ``|dH| <= n eps max(cond(zI - A), ||A|| ||(zI - A)^-1||) ||C|| ||(zI - A)^-1 B|| + eps ||D||``
    (2-norms; Higham, Accuracy and Stability of Numerical Algorithms, 2002, Thm 7.2 and 9.4).
    """
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (sys.A, sys.B, sys.C, sys.D))
    out = np.full(pts.size, _EPS * np.linalg.norm(D, 2))
    n = int(sys.nstates)
    if n == 0:
        return out
    norm_a, norm_c = np.linalg.norm(A, 2), np.linalg.norm(C, 2)
    for i, p in enumerate(pts):
        Z = p * np.eye(n) - A
        Zi = np.linalg.inv(Z)
        kappa = max(np.linalg.cond(Z), norm_a * np.linalg.norm(Zi, 2))
        out[i] += n * _EPS * kappa * norm_c * np.linalg.norm(Zi @ B, 2)
    return out


def _stable_rss(rng, n, p, m, dt):
    while True:
        sysc = control.rss(n, p, m)
        if np.all(np.real(control.poles(sysc)) < -0.05):
            return sysc if dt is None else control.sample_system(sysc, dt, method="tustin")


@pytest.mark.parametrize("dt", [None, 1e-2])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nine_block_lft_equals_eq_3_13(seed, dt):
    np.random.seed(seed)  # noqa: NPY002 (control.rss draws from the global state)
    rng = np.random.default_rng(seed)
    G = _stable_rss(rng, 4, 2, 1, dt)
    Ks = _stable_rss(rng, 3, 1, 2, dt)
    wts = Weights(alpha=0.7, beta1=1.3, beta2=1.6, tr_fb_hz=2.0).for_plant(G[1, 0], 1.0)
    cl = lft_lower(pr.nine_block_plant(G, wts), Ks)
    ts = dt
    tb_pts = (lambda w: np.exp(1j * w * ts)) if dt else (lambda w: 1j * w)
    w = np.geomspace(0.05, 0.9 * np.pi / dt if dt else 300, 60)
    pts = tb_pts(w)
    # oracle: python-control series/feedback for S K2 Gy, pointwise products for eq. (3.13)
    w1 = wts.w1_ss(ts)
    gs = control.series(w1, G)
    S = control.feedback(control.ss([], [], [], [[1.0]], dt or 0), control.series(Ks[0, 1], gs[1, 0]))
    left = np.concatenate([wts.alpha * _fr(gs[0, 0], pts), _fr(gs[1, 0], pts), np.ones((w.size, 1, 1))], 1)
    right = np.concatenate([_fr(Ks, pts), np.ones((w.size, 1, 1))], 2)
    s_ = _fr(S, pts)
    M = left @ (s_ * right)
    M[:, 0, 0] -= wts.alpha * _fr(wts.tr_ss(ts), pts)[:, 0, 0]
    M = wts.W_matrix() @ M @ wts.V_matrix()
    got = _fr(cl, pts)
    # Tolerance: the rounding error of both sides, propagated to first order through the
    # products (entrywise |.|; _fr_err bounds each factor's evaluation).  The realizations are
    # ill-conditioned (cond(zI - A) up to ~7e4 for the closed loop and ~5e6 for gs: lightly
    # damped rss poles), so a fixed 1e-10 was below the error on some BLAS kernels (5.6e-10).
    e_g, e_s, e_k = (_fr_err(sy, pts)[:, None, None] for sy in (gs, S, Ks))
    d_left = np.concatenate([wts.alpha * e_g, e_g, np.zeros((w.size, 1, 1))], 1)
    d_right = np.concatenate([np.broadcast_to(e_k, (w.size, 1, 2)), np.zeros((w.size, 1, 1))], 2)
    a_left, a_s, a_right = np.abs(left), np.abs(s_), np.abs(right)
    d_m = d_left @ (a_s * a_right) + a_left @ (e_s * a_right) + a_left @ (a_s * d_right)
    d_m[:, 0, 0] += wts.alpha * _fr_err(wts.tr_ss(ts), pts)
    bound = np.abs(wts.W_matrix()) @ d_m @ np.abs(wts.V_matrix()) + _fr_err(cl, pts)[:, None, None]
    assert np.all(np.abs(got - M) <= bound)


@pytest.mark.parametrize("seed", [3, 4])
def test_four_block_lft_equals_eq_3_2(seed):
    np.random.seed(seed)  # noqa: NPY002 (control.rss draws from the global state)
    rng = np.random.default_rng(seed)
    G = _stable_rss(rng, 4, 2, 1, None)
    Ks = _stable_rss(rng, 2, 1, 1, None)
    wts = Weights().for_plant(G[1, 0], 1.0)
    cl = lft_lower(pr.four_block_plant(G, wts), Ks)
    gs = control.series(wts.w1_ss(), G[1, 0])
    # oracle: [Gs; 1] S [Ks 1] with S = feedback(1, Ks Gs)
    S = control.feedback(control.ss([], [], [], [[1.0]]), control.series(Ks, gs))
    pts = 1j * np.geomspace(0.05, 300, 50)
    s_ = _fr(S, pts)[:, 0, 0]
    g_ = _fr(gs, pts)[:, 0, 0]
    k_ = _fr(Ks, pts)[:, 0, 0]
    M = np.stack([np.stack([g_ * s_ * k_, g_ * s_], 1), np.stack([s_ * k_, s_], 1)], 1)
    got = _fr(cl, pts)
    # tolerance: both sides' rounding error to first order (_fr_err per factor), as above
    e_g, e_s, e_k = (_fr_err(sy, pts) for sy in (gs, S, Ks))
    a_g, a_s, a_k = np.abs(g_), np.abs(s_), np.abs(k_)
    d_m = np.stack([np.stack([e_g * a_s * a_k + a_g * e_s * a_k + a_g * a_s * e_k,
                              e_g * a_s + a_g * e_s], 1),
                    np.stack([e_s * a_k + a_s * e_k, e_s], 1)], 1)
    assert np.all(np.abs(got - M) <= d_m + _fr_err(cl, pts)[:, None, None])


@pytest.fixture(scope="module")
def toy():
    G = two_mass()
    wts = Weights().for_plant(G[1, 0], 60.0)
    kexp = design_kexp(G[1, 0])
    return G, wts, kexp


def test_J_state_space_equals_frd(toy):
    G, wts, kexp = toy
    K = kexp.K_continuous
    om = np.geomspace(TWO_PI * 1e-3, TWO_PI * 1e4, 20000)
    Gf = FrequencyResponse.from_system(G, om, outputs=["z", "y"], inputs=["u"])
    for fun in (cr.J4, cr.J9):
        ss_val = fun(G, K, wts)
        frd_val = fun(Gf, K, wts)
        assert ss_val.stable
        assert frd_val.value == pytest.approx(ss_val.value, rel=1e-3)
    # K given as FRD data on the same grid (1x2 [K1 K2] with K1 = K2)
    Kf = FrequencyResponse.from_system(control.append(K, K) * control.ss([], [], [], [[1], [1]]), om)
    Kf12 = Kf.with_data(np.swapaxes(Kf.data, 1, 2))
    assert cr.J9(Gf, Kf12, wts).value == pytest.approx(cr.J9(G, K, wts).value, rel=1e-3)


def test_J_discrete_state_space_equals_frd(toy):
    _, wts, _ = toy
    Gd = two_mass(1e-3)
    kd = design_kexp(Gd[1, 0]).K_discrete
    om = np.geomspace(TWO_PI * 1e-3, np.pi / 1e-3 * 0.999, 20000)
    Gf = FrequencyResponse.from_system(Gd, om)
    assert cr.J9(Gf, kd, wts).value == pytest.approx(cr.J9(Gd, kd, wts).value, rel=1e-3)
    assert cr.J4(Gf, kd, wts).value == pytest.approx(cr.J4(Gd, kd, wts).value, rel=1e-3)


def test_shaped_controller_and_final_controller(toy):
    _G, wts, kexp = toy
    Ks = pr.shaped_controller(kexp.K_continuous, wts)
    back = pr.final_controller(Ks, wts)
    pts = 1j * TWO_PI * np.geomspace(0.1, 1e3, 40)
    want = np.asarray(kexp.K_continuous(pts)).ravel()
    assert np.max(np.abs(np.asarray(back(pts)).ravel() / want - 1)) < 1e-6  # minreal tolerance
    # K_exp and W1 both have an integrator: the shaped controller has none (finite DC gain)
    assert np.isfinite(complex(Ks(0)))


def test_internal_stability_positive_and_negative(toy):
    G, _, kexp = toy
    K = kexp.K_continuous
    ok = pr.inferential_loop_stability(G, K)
    assert ok.stable and ok.stability_margin > 0
    # oracle: poles of python-control's feedback(Gy K) loop (states of Gy and K)
    ref = control.poles(control.feedback(control.series(K, G[1, 0]), 1))
    assert np.sort_complex(ok.poles) == pytest.approx(np.sort_complex(ref), rel=1e-6, abs=1e-6)
    bad = pr.inferential_loop_stability(G, 30 * K)  # far too much gain: unstable
    assert not bad.stable and bad.stability_margin < 0
    assert bad.worst_pole.real > 0
    pos = pr.inferential_loop_stability(G, -1 * K)  # positive feedback: unstable
    assert not pos.stable
    # LFT form (Prop. 3.1) on the weighted nine-block plant gives the same verdicts
    wts = Weights().for_plant(G[1, 0], 60.0)
    Ks = pr.shaped_controller(K, wts)
    P9 = pr.nine_block_plant(G, wts)
    Ks12 = control.ss(Ks.A, np.hstack([Ks.B, Ks.B]), Ks.C, np.hstack([Ks.D, Ks.D]))
    assert internal_stability(P9, Ks12).stable
    assert not cr.J9(G, 30 * K, wts).stable


def test_closed_loop_rz_ss_equals_frd(toy):
    G, _, kexp = toy
    K = kexp.K_continuous
    cl = cr.closed_loop_rz(G, K)
    om = np.geomspace(1, 1e4, 300)
    Gf = FrequencyResponse.from_system(G, om)
    clf = cr.closed_loop_rz(Gf, K)
    ref = FrequencyResponse.from_system(cl, om)
    assert np.max(np.abs(clf.data - ref.data)) < 1e-10
    # r_z -> y at DC is 1 (integral action)
    assert abs(complex(cl[1, 0](1e-9j)) - 1) < 1e-6
