"""mu bounds against closed forms, a textbook example and an LMI oracle (cvxpy)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from inferctl.errors import DataError, ShapeError
from inferctl.robust.blocks import BlockStructure, full_block, repeated_scalar
from inferctl.robust.mu import mu_bounds
from inferctl.robust.mu_lower import mu_lower_bound
from inferctl.robust.mu_upper import mu_upper_bound

STRUCTURES = {
    "3 full": BlockStructure((full_block(1), full_block(2), full_block(2))),
    "rep+full": BlockStructure((repeated_scalar(2), full_block(3))),
    "5 scalars": BlockStructure((full_block(1),) * 5),
    "non-square": BlockStructure((full_block(2, 1), full_block(1, 2), full_block(2))),
}


def _rand(n_freq: int, nz: int, nw: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n_freq, nz, nw)) + 1j * rng.standard_normal((n_freq, nz, nw))


def test_one_full_block_is_max_singular_value() -> None:
    st = BlockStructure((full_block(4, 3),))
    M = _rand(30, 4, 3, 1)
    b = mu_bounds(M, st)
    ref = np.linalg.norm(M, 2, axis=(1, 2))  # closed form: mu = sigma_max
    np.testing.assert_allclose(b.upper.value, ref, rtol=1e-12)
    np.testing.assert_allclose(b.lower.value, ref, rtol=1e-8)


def test_one_repeated_scalar_is_spectral_radius() -> None:
    st = BlockStructure((repeated_scalar(3),))
    M = _rand(20, 3, 3, 2)
    b = mu_bounds(M, st)
    ref = np.max(np.abs(np.linalg.eigvals(M)), axis=1)  # closed form: mu = rho
    np.testing.assert_allclose(b.upper.value, ref, rtol=1e-6)
    np.testing.assert_allclose(b.lower.value, ref, rtol=1e-8)


@pytest.mark.parametrize("name", ["3 full", "rep+full", "5 scalars", "non-square"])
def test_rank_one_is_exact(name: str) -> None:
    # closed form (Young 1993; Packard & Doyle 1993, Sec. 9.?): mu(u v^H) = sum_j |u_j||v_j| over
    # full blocks, sum_j |v_j^H u_j| over repeated scalars; both bounds attain it
    st = STRUCTURES[name]
    rng = np.random.default_rng(3)
    u = rng.standard_normal((10, st.n_z)) + 1j * rng.standard_normal((10, st.n_z))
    v = rng.standard_normal((10, st.n_w)) + 1j * rng.standard_normal((10, st.n_w))
    M = u[:, :, None] * np.conj(v)[:, None, :]
    ref = np.zeros(10)
    for blk, rs, cs in zip(st.blocks, st.row_slices(), st.col_slices(), strict=True):
        if blk.kind == "full":
            ref += np.linalg.norm(u[:, rs], axis=1) * np.linalg.norm(v[:, cs], axis=1)
        else:
            ref += np.abs(np.einsum("fi,fi->f", np.conj(v[:, cs]), u[:, rs]))
    b = mu_bounds(M, st)
    np.testing.assert_allclose(b.upper.value, ref, rtol=1e-5)
    np.testing.assert_allclose(b.lower.value, ref, rtol=1e-5)


def test_off_diagonal_two_scalars_closed_form() -> None:
    # M = [[0, a], [b, 0]], Delta = diag(d1, d2): det(I - Delta M) = 1 - d1 d2 a b, so
    # mu = sqrt(|a b|) while sigma_max = max(|a|, |b|)
    st = BlockStructure((full_block(1), full_block(1)))
    a, b = 3.0 + 4.0j, 0.2
    M = np.array([[0, a], [b, 0]])
    r = mu_bounds(M, st)
    assert r.upper.value[0] == pytest.approx(np.sqrt(abs(a * b)), rel=1e-7)
    assert r.lower.value[0] == pytest.approx(np.sqrt(abs(a * b)), rel=1e-7)


def test_skogestad_distillation_decoupling_controller() -> None:
    # Skogestad & Postlethwaite, Multivariable Feedback Control (2nd ed. 2005), Sec. 8.11.3 /
    # Example 8.? : distillation G = 1/(75s+1) [[87.8, -86.4], [108.2, -109.6]], input
    # uncertainty w_I = (s+0.2)/(0.5s+1), w_P = (s/2+0.05)/s, inverse-based K = 0.7/s G^{-1}.
    # Reported: mu_NP = 0.50, mu_RS = 0.53, mu_RP = 5.77 (peaks).
    w = np.logspace(-3, 2, 401)
    s = 1j * w
    G0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    G = G0[None] / (75 * s + 1)[:, None, None]
    K = (0.7 * (75 * s + 1) / s)[:, None, None] * np.linalg.inv(G0)[None]
    eye = np.eye(2)
    wI = ((s + 0.2) / (0.5 * s + 1))[:, None, None]
    wP = ((s / 2 + 0.05) / s)[:, None, None]
    S = np.linalg.inv(eye + G @ K)
    TI = K @ G @ np.linalg.inv(eye + K @ G)
    N = np.block([[-wI * TI, -wI * K @ S], [wP * S @ G, wP * S]])
    rp = mu_bounds(N, BlockStructure((full_block(1), full_block(1), full_block(2))))
    rs = mu_bounds(N[:, :2, :2], BlockStructure((full_block(1), full_block(1))))
    assert np.linalg.norm(N[:, 2:, 2:], 2, axis=(1, 2)).max() == pytest.approx(0.50, abs=0.005)
    assert rs.upper.peak == pytest.approx(0.53, abs=0.005)
    assert rp.upper.peak == pytest.approx(5.77, rel=0.01)
    assert rp.lower.peak == pytest.approx(rp.upper.peak, rel=1e-3)  # 2S+F = 3: mu = upper bound


@pytest.mark.parametrize("name", list(STRUCTURES))
def test_upper_bound_equals_lmi_oracle(name: str) -> None:
    pytest.importorskip("cvxpy")
    from lmi_oracle import lmi_upper_bound  # noqa: PLC0415 -- optional dependency

    st = STRUCTURES[name]
    M = _rand(3, st.n_z, st.n_w, 4)
    ours = mu_upper_bound(M, st).value
    for k in range(M.shape[0]):
        ref = lmi_upper_bound(M[k], st, rtol=1e-8)
        assert ours[k] == pytest.approx(ref, rel=1e-4)
        assert ours[k] <= ref * (1 + 1e-6)  # ours is attained by its D, so never above the LMI


@pytest.mark.parametrize("name", list(STRUCTURES))
def test_lower_below_upper_and_gap_on_random(name: str) -> None:
    st = STRUCTURES[name]
    M = _rand(100, st.n_z, st.n_w, 5)
    b = mu_bounds(M, st)
    assert np.all(b.lower.value <= b.upper.value * (1 + 1e-10))
    gap = b.gap
    # measured gaps (docs/robust.md): ~1e-12 where the bound is exact (2S+F <= 3), a few % at most
    # for five scalar blocks
    if name in ("3 full", "rep+full"):
        assert np.max(gap) < 1e-6
    assert np.median(gap) < 1e-6
    assert np.max(gap) < 0.1


@settings(max_examples=20)
@given(seed=hst.integers(0, 10_000), scale=hst.floats(1e-3, 1e3))
def test_homogeneity_and_bounds(seed: int, scale: float) -> None:
    # identities: mu(c M) = |c| mu(M); rho(M) <= mu(M) <= sigma_max(M) for any structure
    st = STRUCTURES["3 full"]
    M = _rand(2, 5, 5, seed)
    a = mu_upper_bound(M, st).value
    b = mu_upper_bound(scale * M, st).value
    np.testing.assert_allclose(b, scale * a, rtol=1e-6)
    rho = np.max(np.abs(np.linalg.eigvals(M)), axis=1)
    assert np.all(rho <= a * (1 + 1e-9))
    assert np.all(a <= np.linalg.norm(M, 2, axis=(1, 2)) * (1 + 1e-12))


def test_zero_matrix() -> None:
    st = STRUCTURES["3 full"]
    b = mu_bounds(np.zeros((2, 5, 5)), st)
    np.testing.assert_array_equal(b.upper.value, 0.0)
    np.testing.assert_array_equal(b.lower.value, 0.0)


def test_mismatched_structure_is_a_clear_error() -> None:
    st = STRUCTURES["3 full"]
    with pytest.raises(ShapeError, match=r"needs matrices of 5 x 5"):
        mu_upper_bound(np.zeros((3, 4, 5)), st)
    with pytest.raises(ShapeError, match="repeated scalar"):
        repeated_scalar(2).__class__("repeated", 2, 3)
    with pytest.raises(DataError, match="NaN"):
        mu_lower_bound(np.full((5, 5), np.nan), st)
    with pytest.raises(ShapeError, match="integer >= 1"):
        full_block(0)


def test_mussv_block_format() -> None:
    st = BlockStructure.from_mussv([[2, 0], [1, 1], [2, 3]], fixed=(0,))
    assert st.describe() == "[repeated 2 fixed, full 1x1, full 3x2]"
    assert (st.n_z, st.n_w) == (6, 5)
