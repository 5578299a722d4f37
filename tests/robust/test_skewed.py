"""Skewed mu (thesis Def. 7.1, eq. (7.5)) against a closed form, bisection of plain mu and the LMI."""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.errors import ShapeError
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import close_fixed_blocks, skew_columns, skewed_mu

ST = BlockStructure((full_block(1, fixed=True), full_block(1, fixed=True), full_block(3)))


def _rand(n_freq: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    M = 0.3 * (rng.standard_normal((n_freq, 5, 5)) + 1j * rng.standard_normal((n_freq, 5, 5)))
    M[:, :2, :2] *= 0.5  # robustly stable: mu of the uncertainty part < 1
    return M


def test_diagonal_closed_form() -> None:
    # M = diag(m_P, m_1, m_2) with |m_i| < 1: Delta can never make I - M Delta singular, so the
    # smallest destabilizing Delta_P has size 1/|m_P|: mu_s = |m_P| (Def. 7.1), whatever m_i
    st = BlockStructure((full_block(1), full_block(1, fixed=True), full_block(1, fixed=True)))
    M = np.zeros((3, 3, 3), complex)
    M[:, 0, 0] = [2.0, 0.3, 5.0j]
    M[:, 1, 1] = [0.5, 0.9, 0.99]
    M[:, 2, 2] = [0.1, -0.2, 0.7j]
    r = skewed_mu(M, st)
    np.testing.assert_allclose(r.upper, [2.0, 0.3, 5.0], rtol=1e-7)
    np.testing.assert_allclose(r.lower, [2.0, 0.3, 5.0], rtol=1e-7)
    np.testing.assert_allclose(r.rs_upper, [0.5, 0.9, 0.99], rtol=1e-7)


def test_upper_equals_bisection_of_plain_mu() -> None:
    # eq. (7.5): mu_s is the alpha where mu(M diag(I_P, alpha I_Delta)) = alpha; bisection on
    # plain mu upper bounds of the scaled matrix (independent of the direct skewed solve)
    M = _rand(2, 11)
    r = skewed_mu(M, ST)
    plain = ST.sub(range(3), unfix=True)
    for k in range(M.shape[0]):
        lo, hi = 1e-3, 1e3
        for _ in range(48):
            a = np.sqrt(lo * hi)
            if mu_upper_bound(skew_columns(M[k : k + 1], ST, a), plain).value[0] <= a:
                hi = a
            else:
                lo = a
        assert r.upper[k] == pytest.approx(hi, rel=1e-6)


def test_lower_bound_is_a_worst_case_and_tight() -> None:
    M = _rand(30, 12)
    r = skewed_mu(M, ST)
    assert np.all(r.lower <= r.upper * (1 + 1e-10))
    # 2S + F = 3 blocks: the upper bound is exact, the lower bound reaches it
    np.testing.assert_allclose(r.lower, r.upper, rtol=1e-4)


def test_upper_equals_lmi_oracle() -> None:
    pytest.importorskip("cvxpy")
    from lmi_oracle import lmi_upper_bound  # noqa: PLC0415 -- optional dependency

    M = _rand(2, 13)
    r = skewed_mu(M, ST)
    for k in range(2):
        assert r.upper[k] == pytest.approx(lmi_upper_bound(M[k], ST, rtol=1e-8, skewed=True),
                                           rel=1e-4)


def test_not_robustly_stable_is_infinite() -> None:
    M = _rand(3, 14)
    M[1, :2, :2] = np.diag([1.5, 0.2])  # mu of the fixed part 1.5 > 1 at frequency 1
    r = skewed_mu(M, ST)
    assert np.isinf(r.upper[1]) and np.isinf(r.lower[1])
    assert not r.robustly_stable
    assert np.all(np.isfinite(r.upper[[0, 2]]))


def test_close_fixed_blocks_is_upper_lft() -> None:
    # F_u(M, Q) against the explicit formula with a scalar loop (closed form)
    st = BlockStructure((full_block(1), full_block(1, fixed=True)))
    M = np.array([[[1.0, 2.0], [3.0, 0.5]]], complex)
    Q = np.array([[[0.4]]], complex)
    F, smin = close_fixed_blocks(M, st, Q)
    assert F[0, 0, 0] == pytest.approx(1.0 + 2.0 * 0.4 * 3.0 / (1 - 0.5 * 0.4))
    assert smin[0] == pytest.approx(0.8)


def test_needs_fixed_and_free_blocks() -> None:
    with pytest.raises(ShapeError, match="fixed=True"):
        skewed_mu(np.zeros((1, 2, 2)), BlockStructure((full_block(1), full_block(1))))
