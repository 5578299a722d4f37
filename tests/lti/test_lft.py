"""LFTs, star product and internal stability.

References: the per-frequency closed-loop formulas of Zhou-Doyle-Glover Ch. 10
(``F_l = P11 + P12 K (I - P22 K)^{-1} P21``, ``F_u = P22 + P21 D (I - P11 D)^{-1} P12`` and the
Redheffer star product blocks), evaluated with an explicit loop over frequencies with
``np.linalg.inv``; python-control's own evaluation ``sys(s)`` as oracle for the grid evaluator;
hand-derived closed-loop poles for the stability tests.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import internal_stability, lft_lower, lft_upper, star_product


def evaluate(sys, w):
    return FrequencyResponse.from_system(sys, w)

TS = 1e-3


def rand_ss(rng: np.random.Generator, n: int, p: int, m: int, dt: float, stable: bool):
    A = rng.standard_normal((n, n))
    if n == 0:
        return control.ss(
            np.zeros((0, 0)),
            np.zeros((0, m)),
            np.zeros((p, 0)),
            0.5 * rng.standard_normal((p, m)),
            dt,
        )
    if dt:
        rho = max(np.abs(np.linalg.eigvals(A)))
        A = A / rho * (rng.uniform(0.3, 0.95) if stable else rng.uniform(0.5, 1.5))
    elif stable:
        A = A - (max(np.linalg.eigvals(A).real) + rng.uniform(0.2, 2.0)) * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = 0.5 * rng.standard_normal((p, m))
    return control.ss(A, B, C, D, dt)


def grid(dt: float) -> np.ndarray:
    return np.linspace(0.5, 0.95 * np.pi / TS, 37) if dt else np.logspace(-2, 2, 37)


def ref_lft_lower(P: np.ndarray, K: np.ndarray, nu: int, ny: int) -> np.ndarray:
    out = []
    nz, nw = P.shape[1] - ny, P.shape[2] - nu
    for Pk, Kk in zip(P, K, strict=True):  # reference: loop over frequencies
        P11, P12, P21, P22 = Pk[:nz, :nw], Pk[:nz, nw:], Pk[nz:, :nw], Pk[nz:, nw:]
        out.append(P11 + P12 @ Kk @ np.linalg.inv(np.eye(ny) - P22 @ Kk) @ P21)
    return np.array(out)


def ref_lft_upper(P: np.ndarray, Dl: np.ndarray, nu: int, ny: int) -> np.ndarray:
    out = []
    nz, nw = P.shape[1] - ny, P.shape[2] - nu
    for Pk, Dk in zip(P, Dl, strict=True):
        P11, P12, P21, P22 = Pk[:nz, :nw], Pk[:nz, nw:], Pk[nz:, :nw], Pk[nz:, nw:]
        out.append(P22 + P21 @ Dk @ np.linalg.inv(np.eye(nz) - P11 @ Dk) @ P12)
    return np.array(out)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.maximum(1.0, np.abs(b).max(axis=(1, 2)))
    return float((np.abs(a - b).max(axis=(1, 2)) / scale).max())


seeds = st.integers(0, 2**32 - 1)
dts = st.sampled_from([0.0, TS])


@settings(max_examples=25, deadline=None)
@given(seed=seeds, dt=dts, stable=st.booleans())
def test_lft_lower_ss_frd_and_formula_agree(seed: int, dt: float, stable: bool) -> None:
    rng = np.random.default_rng(seed)
    nw, nu, nz, ny = (int(x) for x in rng.integers(1, 3, size=4))
    P = rand_ss(rng, int(rng.integers(1, 5)), nz + ny, nw + nu, dt, stable)
    K = rand_ss(rng, int(rng.integers(0, 3)), nu, ny, dt, stable)
    w = grid(dt)
    gp = GeneralizedPlant(P, nu, ny)
    Pf, Kf = evaluate(P, w), evaluate(K, w)
    ref = ref_lft_lower(Pf.data, Kf.data, nu, ny)
    cl_ss = lft_lower(gp, K)
    cl_frd = lft_lower(Pf, Kf, n_u=nu, n_y=ny)
    assert cl_ss.nstates == P.nstates + K.nstates
    assert rel_err(evaluate(cl_ss, w).data, ref) < 1e-8
    assert rel_err(cl_frd.data, ref) < 1e-10


@settings(max_examples=25, deadline=None)
@given(seed=seeds, dt=dts)
def test_lft_upper_ss_frd_and_formula_agree(seed: int, dt: float) -> None:
    rng = np.random.default_rng(seed)
    nw, nu, nz, ny = (int(x) for x in rng.integers(1, 3, size=4))
    P = rand_ss(rng, int(rng.integers(1, 5)), nz + ny, nw + nu, dt, True)
    Dl = rand_ss(rng, int(rng.integers(0, 3)), nw, nz, dt, True)
    w = grid(dt)
    Pf, Df = evaluate(P, w), evaluate(Dl, w)
    ref = ref_lft_upper(Pf.data, Df.data, nu, ny)
    fu = lft_upper(P, Dl, n_u=nu, n_y=ny)
    assert rel_err(evaluate(fu, w).data, ref) < 1e-8
    assert rel_err(lft_upper(Pf, Df, n_u=nu, n_y=ny).data, ref) < 1e-10


@settings(max_examples=20, deadline=None)
@given(seed=seeds, dt=dts)
def test_star_product_blocks(seed: int, dt: float) -> None:
    """Each block of S(P, K) against the Redheffer formulas (ZDG Sec. 10.4)."""
    rng = np.random.default_rng(seed)
    nw, nu, nz, ny, nw2, nz2 = (int(x) for x in rng.integers(1, 3, size=6))
    P = rand_ss(rng, 3, nz + ny, nw + nu, dt, True)
    K = rand_ss(rng, 2, nu + nz2, ny + nw2, dt, True)
    S = star_product(GeneralizedPlant(P, nu, ny), GeneralizedPlant(K, nw2, nz2))
    assert (S.n_u, S.n_y) == (nw2, nz2)
    w = grid(dt)
    p, k, s = evaluate(P, w).data, evaluate(K, w).data, evaluate(S.sys, w).data
    P11, P12, P21, P22 = p[:, :nz, :nw], p[:, :nz, nw:], p[:, nz:, :nw], p[:, nz:, nw:]
    K11, K12, K21, K22 = k[:, :nu, :ny], k[:, :nu, ny:], k[:, nu:, :ny], k[:, nu:, ny:]
    inv = np.linalg.inv
    Iy, Iu = np.eye(ny), np.eye(nu)
    S11 = P11 + P12 @ K11 @ inv(Iy - P22 @ K11) @ P21
    S12 = P12 @ inv(Iu - K11 @ P22) @ K12
    S21 = K21 @ inv(Iy - P22 @ K11) @ P21
    S22 = K22 + K21 @ P22 @ inv(Iu - K11 @ P22) @ K12
    ref = np.block([[S11, S12], [S21, S22]])
    assert rel_err(s, ref) < 1e-8


@settings(max_examples=15, deadline=None)
@given(seed=seeds, dt=dts)
def test_star_product_associative_and_consistent_with_lft(seed: int, dt: float) -> None:
    rng = np.random.default_rng(seed)
    P = GeneralizedPlant(rand_ss(rng, 2, 3, 3, dt, True), 1, 1)  # [w1;u1]->[z1;y1]
    Q = GeneralizedPlant(rand_ss(rng, 2, 2, 2, dt, True), 1, 1)  # [y1;w2]->[u1;z2]
    R = GeneralizedPlant(rand_ss(rng, 1, 1, 1, dt, True), 0, 0)  # closes Q's lower channels
    left = star_product(star_product(P, Q), R)
    right = star_product(P, star_product(Q, R))
    w = grid(dt)
    a, b = evaluate(left.sys, w).data, evaluate(right.sys, w).data
    assert rel_err(a, b) < 1e-8
    # S(P, S(Q, R)) = F_l(P, F_l(Q, R))
    inner = lft_lower(Q.sys, R.sys, n_u=1, n_y=1)
    c = evaluate(lft_lower(P.sys, inner, n_u=1, n_y=1), w).data
    assert rel_err(c, b) < 1e-8


def test_internal_stability_closed_form_continuous() -> None:
    # G = 1/(s - 1), P = [[G, G], [-G, -G]], u = K y with K = 2: x' = x + w + u, y = -x,
    # u = -2x  ->  closed-loop pole at -1 (hand derivation).
    G = control.ss(1.0, 1.0, 1.0, 0.0)
    P = control.ss(1.0, [[1.0, 1.0]], [[1.0], [-1.0]], np.zeros((2, 2)))
    r = internal_stability(GeneralizedPlant(P, 1, 1), control.ss([], [], [], [[2.0]]))
    assert r.stable
    assert r.max_real_part == pytest.approx(-1.0, abs=1e-12)
    # cancelling the unstable pole: K = 2 (s - 1)/(s + 2) -> F_l has a hidden pole at +1
    K = control.ss(control.tf([2.0, -2.0], [1.0, 2.0]))
    r2 = internal_stability(P, K, n_u=1, n_y=1)
    assert not r2.stable
    assert r2.max_real_part == pytest.approx(1.0, abs=1e-9)
    del G


def test_internal_stability_closed_form_discrete() -> None:
    # x+ = 2x + w + u, y = -x, u = 1.5 y  ->  x+ = 0.5 x: spectral radius 0.5
    P = control.ss(2.0, [[1.0, 1.0]], [[1.0], [-1.0]], np.zeros((2, 2)), TS)
    r = internal_stability(P, control.ss([], [], [], [[1.5]], TS), n_u=1, n_y=1)
    assert r.stable
    assert r.spectral_radius == pytest.approx(0.5, abs=1e-12)


def test_ill_posed_and_mismatched_raise() -> None:
    P = control.ss([], [], [], np.ones((2, 2)))
    with pytest.raises(DataError, match="not well posed"):
        lft_lower(P, control.ss([], [], [], [[1.0]]), n_u=1, n_y=1)
    with pytest.raises(DataError, match="time bases differ"):
        lft_lower(P, control.ss([[0.5]], [[1.0]], [[1.0]], [[0.5]], TS), n_u=1, n_y=1)
    # a static gain carries no time base: it takes the plant's
    assert lft_lower(P, control.ss([], [], [], [[0.5]], TS), n_u=1, n_y=1).dt == 0
    with pytest.raises(ShapeError):
        lft_lower(P, control.ss([], [], [], np.ones((2, 1))), n_u=1, n_y=1)
    w = np.array([1.0, 2.0])
    Pf = FrequencyResponse(w, np.ones((2, 2, 2)))
    with pytest.raises(DataError, match="not well posed"):
        lft_lower(Pf, FrequencyResponse(w, np.ones((2, 1, 1))), n_u=1, n_y=1)
    with pytest.raises(ShapeError, match="n_u and n_y"):
        lft_lower(Pf, FrequencyResponse(w, np.ones((2, 1, 1))))


def test_evaluate_matches_python_control() -> None:
    rng = np.random.default_rng(1)
    for dt in (0.0, TS):
        sys = rand_ss(rng, 5, 2, 3, dt, False)
        w = grid(dt)
        pts = 1j * w if not dt else np.exp(1j * w * dt)
        ref = np.moveaxis(np.asarray(sys(pts, squeeze=False)), -1, 0)
        assert rel_err(evaluate(sys, w).data, ref) < 1e-10
