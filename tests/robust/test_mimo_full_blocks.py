"""Full complex (non-square) blocks in the mu bounds and the full-block consistent gamma (issue 20 item 5).

References: for a single full block ``Delta`` the structured singular value is the spectral
norm, ``mu(M) = sigma_max(M)`` (a D-scaling ``d I`` commutes with ``M``; the rank-one
``Q = v u^H`` from the top singular pair attains it), so both bounds must equal the SVD.  For two
full blocks with ``Delta_hat`` and an isotropic ball ``||Delta - Delta_hat||_F <= rho`` the largest
``||Delta||_2`` is ``sigma_max(Delta_hat) + rho`` (triangle inequality, attained by
``Delta_hat + rho u v^H``), and for ``Delta_hat = 0`` with ``P Xi Q`` it is
``sigma_max(P) sigma_max(Q)``: closed forms.  The tolerance 1e-6 is the method of centers'
stopping rule (relative level gap 1e-6 in ``t = mu^2``, i.e. 5e-7 in mu, docs/robust.md Sec. 2).
"""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.robust import BlockStructure, full_block
from inferctl.robust.mimo_analysis import balance_blocks
from inferctl.robust.mimo_gamma import mimo_consistent_gamma
from inferctl.robust.mu_lower import mu_lower_bound
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skewed_mu
from inferctl.validate.mimo_consistent import MimoEllipsoid


def _cplx(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


@pytest.mark.parametrize("shape", [(2, 2), (2, 3), (3, 1)])
def test_single_full_block_mu_is_sigma_max(shape):
    rng = np.random.default_rng(3)
    n_z, n_w = shape
    M = _cplx(rng, 8, n_z, n_w)
    st = BlockStructure((full_block(n_z, n_w),))
    smax = np.linalg.svd(M, compute_uv=False)[:, 0]
    up = mu_upper_bound(M, st).value
    lo = mu_lower_bound(M, st).value
    np.testing.assert_allclose(up, smax, rtol=1e-9)
    np.testing.assert_allclose(lo, smax, rtol=1e-9)


def test_two_full_blocks_skewed_mu_closed_form():
    """``max_{sigma(Xi) <= 1} sigma(P Xi Q) = sigma(P) sigma(Q)`` with badly scaled channels."""
    rng = np.random.default_rng(4)
    P, Q = _cplx(rng, 6, 2, 2), _cplx(rng, 6, 3, 3)
    P *= 1e4  # physical units: the balancing must make this irrelevant
    M = np.zeros((6, 5, 5), complex)
    M[:, :2, 3:] = P
    M[:, 2:, :3] = Q
    st = BlockStructure((full_block(2, 3), full_block(3, 2, fixed=True)))
    s = skewed_mu(balance_blocks(M, st), st)
    ref = np.linalg.svd(P, compute_uv=False)[:, 0] * np.linalg.svd(Q, compute_uv=False)[:, 0]
    np.testing.assert_allclose(s.upper, ref, rtol=1e-6)
    np.testing.assert_allclose(s.lower, ref, rtol=1e-6)


def test_consistent_gamma_of_an_isotropic_ball():
    rng = np.random.default_rng(5)
    F, r, c = 7, 2, 3
    center = _cplx(rng, F, r, c)
    s2 = rng.uniform(0.1, 2.0, F)
    S = s2[:, None, None] * np.eye(r * c)[None].astype(complex)
    radius = 1.7
    el = MimoEllipsoid("u", "test", np.arange(1.0, F + 1), center, S, radius, np.zeros(F),
                       np.zeros(F), 0.9, "chi2")
    g = mimo_consistent_gamma(el)
    ref = np.linalg.svd(center, compute_uv=False)[:, 0] + radius * np.sqrt(s2)
    np.testing.assert_allclose(g.kron_loss, 1.0, atol=1e-12)
    np.testing.assert_allclose(g.upper, ref, rtol=1e-6)
    np.testing.assert_allclose(g.lower, ref, rtol=1e-6)
    assert g.structure == "[full 2x3, full 3x2 fixed]"
