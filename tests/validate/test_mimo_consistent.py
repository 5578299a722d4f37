"""MIMO dual-Youla perturbations and the full-block consistent gamma (issue 20 item 5, tests b and d).

(b) A constructed truth: a 2-input, 2-measurement, 1-performance model and controller, and a
known ``Delta_0`` per line; the truth is the plant of the set (6.25) at ``Delta_0``.  References:
the inverse map (6.15) and the data equation must return ``Delta_0`` from exact data (1e-9
relative: the linear algebra is conditioned by ``cond([Ny, Dk; D, -Nk])`` and ``cond(De)``, both
below 1e3 on this grid, times rounding); with circular complex normal noise of a known covariance
(``K y + u`` noise-free, as in closed loop) the truth lies in the chi-square ellipsoid with
probability ``p`` exactly, so over ``N`` Monte Carlo lines the fraction inside is ``p`` within
``4 sqrt(p (1 - p) / N)``, and since the consistent gamma bounds every ``||Delta||`` in the
ellipsoid, ``||Delta_0||_2 <= gamma`` holds at least that often.

(d) SISO: for ``m = p = q = 1`` the MIMO consistent gamma equals the exact disc result of
:mod:`inferctl.validate.perturbation` (one active disc: ``|centre| + radius``).  Both are closed
forms of the same numbers (the right factor has the modulus of ``Dk = De``, module docstring of
:mod:`inferctl.validate.mimo_youla`); they differ by the Riccati solutions' rounding (~1e-12) and
the skewed-mu stopping rule (5e-7 in mu, docs/robust.md Sec. 2): tolerance 1e-6.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from inferctl.lti.frd import FrequencyResponse
from inferctl.robust.mimo_gamma import mimo_consistent_gamma
from inferctl.validate.disturbance import ValidationData
from inferctl.validate.mimo_consistent import (
    MimoValidationData,
    column_scaling,
    ellipsoid_radius,
    mimo_block_problem,
    mimo_ellipsoid,
)
from inferctl.validate.mimo_youla import (
    mimo_closed_loop_column,
    mimo_delta_from_plant,
    mimo_plant_from_delta,
    mimo_youla_grid,
)
from inferctl.validate.perturbation import block_problem, exact_gamma
from inferctl.validate.youla import dual_youla, youla_grid

TS = 1e-3


def _plant(seed: int, n_out: int, m: int) -> control.StateSpace:
    rng = np.random.default_rng(seed)
    n = 4
    A = np.zeros((n, n))
    for i in range(n // 2):
        r, th = 0.7 + 0.2 * rng.random(), np.pi * (0.05 + 0.5 * rng.random())
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = r * np.array([[np.cos(th), -np.sin(th)],
                                                              [np.sin(th), np.cos(th)]])
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((n_out, n)),
                      0.1 * rng.standard_normal((n_out, m)), TS)


def _controller(m: int, p: int, seed: int = 7) -> control.StateSpace:
    K0 = 0.1 * np.random.default_rng(seed).standard_normal((m, p))
    return control.ss(0.9 * np.eye(p), np.eye(p), 0.4 * K0, K0, TS)


def _cplx(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _noise_map(Kf: np.ndarray, q: int, p: int, m: int, A: np.ndarray) -> np.ndarray:
    """``vec [Vz; Vy; Vu]`` (row-major) from ``vec [Vz; Vy]`` (covariance factor ``A``), ``Vu = -K Vy``."""
    F = Kf.shape[0]
    n = q + p + m
    E = np.zeros((F, n * m, (q + p) * m), complex)
    for i in range(q + p):
        for k in range(m):
            E[:, i * m + k, i * m + k] = 1.0
    for a in range(m):
        for b in range(p):
            for k in range(m):
                E[:, (q + p + a) * m + k, (q + b) * m + k] = -Kf[:, a, b]
    return np.asarray(E @ A)


@pytest.fixture(scope="module")
def setup():
    q, p, m = 1, 2, 2
    G, K = _plant(1, q + p, m), _controller(m, p)
    w = 2 * np.pi * np.linspace(5.0, 400.0, 10)
    grid = mimo_youla_grid(G, K, q, w)
    rng = np.random.default_rng(11)
    dz0, du0 = 0.2 * _cplx(rng, w.size, q, m), 0.2 * _cplx(rng, w.size, p, m)
    return q, p, m, K, w, grid, dz0, du0


def test_perturbation_recovered_from_exact_data(setup):
    q, p, m, K, w, grid, dz0, du0 = setup
    assert grid.bezout_max < 1e-12 and grid.coprime_max < 1e-10
    G0 = mimo_plant_from_delta(grid, dz0, du0)
    d = mimo_delta_from_plant(grid, G0)
    np.testing.assert_allclose(d.delta_z, dz0, rtol=0, atol=1e-9 * np.abs(dz0).max())
    np.testing.assert_allclose(d.delta_u, du0, rtol=0, atol=1e-9 * np.abs(du0).max())
    # the closed loop of the truth (6.45) equals [G0; I] (I + K G0y)^{-1}
    Kf = np.asarray(FrequencyResponse.from_system(K, w).data)
    Si = np.linalg.inv(np.eye(m) + Kf @ G0[:, q:, :])
    T0 = np.concatenate([G0 @ Si, Si], axis=1)
    np.testing.assert_allclose(mimo_closed_loop_column(grid, dz0, du0), T0, rtol=0,
                               atol=1e-9 * np.abs(T0).max())
    cov = np.broadcast_to(np.eye((q + p + m) * m), (w.size, (q + p + m) * m, (q + p + m) * m))
    data = MimoValidationData("exact", w, T0, cov.astype(complex))
    for blk, ref in (("z", dz0), ("u", du0)):
        el = mimo_ellipsoid(mimo_block_problem(grid, data, blk), probability=0.9)
        np.testing.assert_allclose(el.center, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("kron", [True, False])
def test_consistent_gamma_covers_the_truth_monte_carlo(setup, kron):
    q, p, m, K, w, grid, dz0, du0 = setup
    F, N, prob = w.size, 300, 0.9
    rng = np.random.default_rng(21 + kron)
    Kf = np.asarray(FrequencyResponse.from_system(K, w).data)
    if kron:  # equal noise in the experiments of an orthogonal design: C kron I
        A = np.einsum("fab,cd->facbd", _cplx(rng, F, q + p, q + p), np.eye(m)).reshape(
            F, (q + p) * m, (q + p) * m)
    else:
        A = _cplx(rng, F, (q + p) * m, (q + p) * m)
    L = 0.05 * _noise_map(Kf, q, p, m, A)
    cov = L @ np.conj(np.swapaxes(L, 1, 2))
    T0 = mimo_closed_loop_column(grid, dz0, du0)
    eps = (rng.standard_normal((N, F, L.shape[2])) + 1j * rng.standard_normal((N, F, L.shape[2])))
    V = np.einsum("fij,nfj->nfi", L, eps / np.sqrt(2)).reshape(N * F, q + p + m, m)
    tile = {f.name: (np.tile(getattr(grid, f.name), (N,) + (1,) * (getattr(grid, f.name).ndim - 1))
                     if isinstance(getattr(grid, f.name), np.ndarray) else getattr(grid, f.name))
            for f in dataclasses.fields(grid)}
    big = dataclasses.replace(grid, **tile)
    data = MimoValidationData("mc", big.omega_rad_s, np.tile(T0, (N, 1, 1)) + V,
                              np.tile(cov, (N, 1, 1)))
    tol = 4 * np.sqrt(prob * (1 - prob) / (N * F))
    for blk, d0 in (("z", dz0), ("u", du0)):
        el = mimo_ellipsoid(mimo_block_problem(big, data, blk), probability=prob)
        truth = np.tile(d0, (N, 1, 1))
        inside = el.contains(truth)
        assert abs(inside.mean() - prob) <= tol, (blk, inside.mean())
        g = mimo_consistent_gamma(el)
        norm0 = np.linalg.svd(truth, compute_uv=False)[:, 0]
        assert np.all(norm0[inside] <= g.upper[inside] * (1 + 1e-9))
        assert (norm0 <= g.upper).mean() >= prob - tol
        assert np.all(g.lower <= g.upper * (1 + 1e-9))
        if kron or blk == "z":  # exact containment: the two bounds meet
            assert np.max(g.kron_loss) < 1 + 1e-9 and np.max(g.gap) < 1e-5


def test_radius_quantiles():
    # k = 1: the SISO disc radius sqrt(chi2_2(p)/2) = sqrt(-ln(1 - p)) (exponential tail)
    assert ellipsoid_radius(0.99, 1) == pytest.approx(np.sqrt(-np.log(0.01)), rel=1e-12)
    # Hotelling -> chi-square as the degrees of freedom grow; always larger for finite nu
    r_chi = ellipsoid_radius(0.99, 4)
    r_h = [ellipsoid_radius(0.99, 4, quantile="hotelling", dof=nu) for nu in (8, 80, 80000)]
    assert r_h[0] > r_h[1] > r_h[2] > r_chi and r_h[2] == pytest.approx(r_chi, rel=1e-3)


def test_siso_special_case_equals_the_disc_method():
    beta1 = 0.7
    G, K = _plant(3, 2, 1), _controller(1, 1, seed=2)
    w = 2 * np.pi * np.linspace(3.0, 450.0, 12)
    dy = dual_youla(G, K, beta1=beta1)
    sgrid = youla_grid(dy, w)
    mgrid = mimo_youla_grid(G, K, 1, w, K1=beta1 * K, rcf_weight=np.sqrt(1 + beta1 ** 2))
    # the same spectral factor: here even the phase agrees (Dk = De), not only the modulus
    np.testing.assert_allclose(mgrid.Dk[:, 0, 0], sgrid.Dk, rtol=1e-9)
    rng = np.random.default_rng(5)
    Kf = np.asarray(FrequencyResponse.from_system(K, w).data)
    L = 0.02 * _noise_map(Kf, 1, 1, 1, _cplx(rng, w.size, 2, 2))
    cov = L @ np.conj(np.swapaxes(L, 1, 2))
    G0 = mimo_plant_from_delta(mgrid, 0.1 * _cplx(rng, w.size, 1, 1), 0.1 * _cplx(rng, w.size, 1, 1))
    Si = 1.0 / (1.0 + Kf[:, 0, 0] * G0[:, 1, 0])
    col = np.stack([G0[:, 0, 0] * Si, G0[:, 1, 0] * Si, Si], axis=1)
    col = col + np.einsum("fij,fj->fi", L, _cplx(rng, w.size, 2) / np.sqrt(2))
    sdata = ValidationData("siso", w, col, cov, 8)
    mdata = MimoValidationData("siso", w, col[:, :, None], cov)
    for blk in ("u", "z"):
        ref = exact_gamma(block_problem(sgrid, sdata, blk, probability=0.99)).consistent
        g = mimo_consistent_gamma(mimo_ellipsoid(mimo_block_problem(mgrid, mdata, blk),
                                                 probability=0.99))
        np.testing.assert_allclose(g.upper, ref, rtol=1e-6)
        np.testing.assert_allclose(g.lower, ref, rtol=1e-6)


def test_column_scaling_is_a_change_of_coordinates(setup):
    """``Delta`` in the set iff ``Delta diag(s)^{-1}`` in the scaled set (same quadratic form)."""
    q, p, m, _, w, grid, dz0, du0 = setup
    rng = np.random.default_rng(8)
    L = 0.05 * _cplx(rng, w.size, (q + p + m) * m, (q + p + m) * m)
    cov = L @ np.conj(np.swapaxes(L, 1, 2))
    data = MimoValidationData("s", w, mimo_closed_loop_column(grid, dz0, du0), cov)
    el = mimo_ellipsoid(mimo_block_problem(grid, data, "u"), probability=0.9)
    s = column_scaling(el)
    assert s.shape == (m,) and np.max(s) == 1.0
    sc = el.column_scaled(np.array([1.0, 1e-3]))
    for k in range(20):
        D = el.center + 0.3 * k / 10 * _cplx(rng, w.size, p, m) * np.sqrt(
            np.real(np.diagonal(el.shape_matrix, axis1=1, axis2=2))).reshape(w.size, p, m)
        np.testing.assert_array_equal(el.contains(D), sc.contains(D / np.array([1.0, 1e-3])))
