"""Smallest and consistent perturbation (thesis Sec. 6.2.3, Def. 6.3, Prop. 6.1; SPEC stage 7).

References: closed forms for one and two discs; cvxpy (independent SOCP solver) for the convex
``min |Delta|`` problems and the general GSSV with a full block; dense sampling of the circles
for the non-convex ``max |Delta|``; the twin's exact FRF for the exactness test (noise-free data
determine ``Delta`` exactly, eq. 6.15).
"""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest

from inferctl.design.kexp import KEXP_PARAMS, design_kexp
from inferctl.errors import DataError
from inferctl.experiment.datasets import run_experiment
from inferctl.experiment.multisine import design_multisine
from inferctl.plant.fem import engineer_model
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.validate.discs import farthest_modulus, inflation, nearest_modulus
from inferctl.validate.disturbance import DisturbanceModel, ValidationData, disturbance_model, validation_data
from inferctl.validate.onecentre import min_weighted_max
from inferctl.validate.perturbation import BlockProblem, block_problem, exact_gamma
from inferctl.validate.ssv import (
    GssvBlock,
    bisection_gamma,
    gssv,
    validation_matrices,
    validation_mu,
)
from inferctl.validate.youla import delta_from_plant, dual_youla, youla_grid


def _random_discs(rng: np.random.Generator, F: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Discs around a common point (so they intersect), centres spread around 1 + 1j."""
    x = 1 + 1j + 0.3 * (rng.standard_normal(F) + 1j * rng.standard_normal(F))
    rho = rng.uniform(0.2, 1.0, (F, n))
    ang = rng.uniform(0, 2 * np.pi, (F, n))
    p = x[:, None] + rng.uniform(0, 1, (F, n)) * rho * np.exp(1j * ang)
    return p, rho


def test_single_disc_closed_form():
    p = np.array([[3 + 4j], [0.5 + 0j], [0j]])
    rho = np.array([[1.0], [2.0], [0.7]])
    np.testing.assert_allclose(nearest_modulus(p, rho), [4.0, 0.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(farthest_modulus(p, rho), [6.0, 2.5, 0.7], rtol=1e-14)


def test_inflation_two_disjoint_discs():
    """Two disjoint discs meet when ``kappa (rho1 + rho2) = |p1 - p2|``."""
    p = np.array([[0j, 3 + 4j]])
    rho = np.array([[1.0, 1.5]])
    assert inflation(p, rho)[0] == pytest.approx(5 / 2.5, rel=1e-10)


def test_farthest_by_sampling():
    rng = np.random.default_rng(4)
    p, rho = _random_discs(rng, 200, 3)
    far = farthest_modulus(p, rho)
    near = nearest_modulus(p, rho)
    th = np.exp(1j * np.linspace(0, 2 * np.pi, 20001))
    for k in range(p.shape[0]):
        pts = (p[k][:, None] + rho[k][:, None] * th[None]).ravel()
        ok = np.all(np.abs(pts[:, None] - p[k][None]) <= rho[k][None] * (1 + 1e-12), axis=1)
        mod = np.abs(pts[ok])
        # sampled boundary: exact bound on one side, grid spacing (3e-4) at a corner on the other
        assert far[k] >= mod.max() - 1e-12 and far[k] <= mod.max() + 1e-3
        assert near[k] <= mod.min() + 1e-12 and near[k] >= mod.min() - 1e-3


def test_nearest_against_cvxpy():
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(5)
    p, rho = _random_discs(rng, 15, 3)
    near = nearest_modulus(p, rho)
    for k in range(p.shape[0]):
        x = cp.Variable(complex=True)
        cons = [cp.abs(x - p[k, q]) <= rho[k, q] for q in range(3)]
        val = cp.Problem(cp.Minimize(cp.abs(x)), cons).solve()
        assert near[k] == pytest.approx(val, abs=1e-6)


def test_one_centre_against_cvxpy():
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(6)
    p = rng.standard_normal((10, 3)) + 1j * rng.standard_normal((10, 3))
    wt = rng.uniform(0.2, 3.0, (10, 3))
    val, arg = min_weighted_max(p, wt)
    for k in range(10):
        x = cp.Variable(complex=True)
        ref = cp.Problem(cp.Minimize(cp.max(cp.hstack([wt[k, i] * cp.abs(x - p[k, i])
                                                      for i in range(3)])))).solve()
        assert val[k] == pytest.approx(ref, rel=1e-6)
        assert np.max(wt[k] * np.abs(arg[k] - p[k])) == pytest.approx(val[k], rel=1e-12)


def _problem(rng: np.random.Generator, F: int, n: int) -> BlockProblem:
    """A random validation equation ``c = a Delta + T_v diag(delta) vbar``."""
    a = rng.standard_normal((F, n)) + 1j * rng.standard_normal((F, n))
    delta = 0.3 * (rng.standard_normal(F) + 1j * rng.standard_normal(F))
    Q, _ = np.linalg.qr(rng.standard_normal((F, n, n)) + 1j * rng.standard_normal((F, n, n)))
    vbar = rng.uniform(0.05, 0.5, (F, n))
    d = rng.uniform(0, 1, (F, n)) * np.exp(2j * np.pi * rng.uniform(0, 1, (F, n)))
    c = a * delta[:, None] + np.einsum("fij,fj->fi", Q, d * vbar)
    dist = DisturbanceModel(tuple("abc"[:n]), Q, vbar**2, vbar, 0.99, False)
    return BlockProblem("u", "synthetic", np.linspace(1, 2, F), c, a, dist)


def test_exact_gamma_against_cvxpy_socp():
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(7)
    pb = _problem(rng, 12, 2)
    res = exact_gamma(pb)
    ct, at, vb = pb.rotated()
    for k in range(12):
        x = cp.Variable(complex=True)
        cons = [cp.abs(ct[k, q] - at[k, q] * x) <= vb[k, q] for q in range(2)]
        val = cp.Problem(cp.Minimize(cp.abs(x)), cons).solve()
        assert res.smallest[k] == pytest.approx(val, abs=1e-6)


def test_bisection_agrees_with_exact():
    rng = np.random.default_rng(8)
    for n in (1, 2, 3):
        pb = _problem(rng, 300, n)
        res = exact_gamma(pb)
        gb = bisection_gamma(pb, res.discs, rtol=1e-10, mu_tol=1e-10)
        scale = np.max(np.abs(res.discs.centres) + res.discs.radii, axis=1)
        # bracket width 1e-10 plus the mu slack 1e-10 (relative to the disc scale)
        assert np.all(np.abs(gb - res.smallest) <= 1e-9 * scale)
        assert np.sum(res.smallest == 0) > 0 and np.sum(res.smallest > 0) > 0


def test_prop_6_1_general_gssv_matches_vectorized():
    """mu(M11 - M12 X22 M21, M21 - M22 X22 M21) from M_bar (Prop. 6.1) by the general routine."""
    rng = np.random.default_rng(9)
    pb = _problem(rng, 20, 2)
    ct, at, vb = pb.rotated()
    for gamma in (0.05, 0.3, 1.0):
        mu_vec = validation_mu(ct, at, vb, np.full(20, gamma))
        for k in range(20):
            Tv = pb.disturbance.Tv[k]
            Mb = validation_matrices(pb.c[k], pb.a[k] / 2.0, 2.0, Tv, vb[k], gamma)
            m = 3  # perturbation channels: two disturbance components and Delta
            M11, M12, M21, M22 = Mb[:m, :m], Mb[:m, m:], Mb[m:, :m], Mb[m:, m:]
            X22 = np.linalg.pinv(M22)
            M = M11 - M12 @ X22 @ M21
            N = M21 - M22 @ X22 @ M21
            mu = gssv(M, N, [GssvBlock.scalar()] * 3)
            assert mu == pytest.approx(mu_vec[k], rel=1e-8)
            # the same with the perturbation declared as a (1x1) full block: SLSQP path
            mu_f = gssv(M, N, [GssvBlock.scalar(), GssvBlock.scalar(), GssvBlock.full(1, 1)])
            assert mu_f == pytest.approx(mu_vec[k], rel=1e-5)


def test_gssv_full_block_against_cvxpy():
    """A 2x2 full block and a scalar: min max(||w_1|| / ||u_1||, |delta|) over N w = 0, v* w = 1."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(10)
    u = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    v = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    N = rng.standard_normal((1, 3)) + 1j * rng.standard_normal((1, 3))
    M = np.outer(u, v.conj())
    mu = gssv(M, N, [GssvBlock.full(2, 2), GssvBlock.scalar()])
    w1 = cp.Variable(2, complex=True)
    d = cp.Variable(complex=True)
    t = cp.Variable()
    w = cp.hstack([w1, d * u[2]])
    cons = [N @ w == 0, v.conj() @ w == 1, cp.norm(w1) <= t * np.linalg.norm(u[:2]), cp.abs(d) <= t]
    ref = cp.Problem(cp.Minimize(t), cons).solve()
    assert 1 / mu == pytest.approx(ref, rel=1e-5)


def test_gssv_repeated_scalar_against_cvxpy():
    """A repeated scalar block ``delta I_2`` and a full 1x2 block (Def. 6.3 structures)."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(11)
    u = rng.standard_normal(4) + 1j * rng.standard_normal(4)
    v = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    N = rng.standard_normal((1, 3)) + 1j * rng.standard_normal((1, 3))
    # blocks: delta I_2 maps u[0:2] -> w[0:2]; full 1x2 maps u[2:4] -> w[2]
    M = np.outer(u, v.conj())  # (4 x 3): columns = block outputs
    mu = gssv(M, N, [GssvBlock.scalar(2), GssvBlock.full(1, 2)])
    d = cp.Variable(complex=True)
    w2 = cp.Variable(complex=True)
    t = cp.Variable()
    w = cp.hstack([d * u[0], d * u[1], w2])
    cons = [N @ w == 0, v.conj() @ w == 1, cp.abs(d) <= t, cp.abs(w2) <= t * np.linalg.norm(u[2:])]
    ref = cp.Problem(cp.Minimize(t), cons).solve()
    assert 1 / mu == pytest.approx(ref, rel=1e-5)


def test_exactness_noise_free_twin():
    """Noise-free twin, nonlinearity off: smallest gamma = true |Delta| (6.15) to 1e-6 relative.

    The model is the engineer's FEM model (ZOH at 1 kHz) with K_exp tuned on it; the data are a
    noise-free closed-loop multisine run of the twin; the truth is the twin's exact FRF.
    """
    p = replace(TwinParams(), quantization_m=0.0, noise_std_m=0.0, drift_std_m=0.0,
                bracket_k3_n_m3=0.0)
    twin = DigitalTwin.build(p)
    fem = engineer_model()
    k = design_kexp(fem[1, 0], params=KEXP_PARAMS, crossover_hz=11.0, ts_s=twin.ts_s)
    dy = dual_youla(control.c2d(fem, twin.ts_s, "zoh"), k.K_discrete, beta1=1.25)
    ms = design_multisine(ts_s=twin.ts_s, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms=1.25,
                          seed=7)
    res = run_experiment(twin, k.K_discrete, ms, n_periods=32, n_transient=30, seed=1)
    d = validation_data(res.frf, ms, "noise-free")
    g = youla_grid(dy, d.omega_rad_s)
    truth = delta_from_plant(g, twin.frf(d.omega_rad_s))
    for blk, true in (("u", truth.delta_u), ("z", truth.delta_z)):
        ex = exact_gamma(block_problem(g, d, blk))
        np.testing.assert_allclose(ex.smallest, np.abs(true), rtol=1e-6)
        np.testing.assert_allclose(ex.consistent, np.abs(true), rtol=1e-6)


def test_bad_covariance_and_absent_delta():
    """A covariance that is not positive semidefinite is an error; so is a block whose
    perturbation does not enter the data (``a = 0``)."""

    F = 4
    cov = np.tile(np.diag([1.0, -0.5, 1.0]).astype(complex), (F, 1, 1))
    d = ValidationData("bad", np.linspace(1, 4, F), np.ones((F, 3), complex), cov, 10)
    with pytest.raises(DataError, match="positive semidefinite"):
        disturbance_model(d, ("z", "y", "u"))
    rng = np.random.default_rng(12)
    pb = _problem(rng, F, 2)
    pb0 = BlockProblem("u", "zero", pb.omega_rad_s, pb.c, 0 * pb.a, pb.disturbance)
    with pytest.raises(DataError, match="does not enter"):
        exact_gamma(pb0)
