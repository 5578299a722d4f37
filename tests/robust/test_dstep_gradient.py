"""The D-step polish's analytic Jacobian (d log sigma_max / d log d_j = |u_j|^2 - |v_j|^2).

Reference: central finite differences of ``scaled_sigma`` (independent code path, values only);
the truncation error of a central difference with step h is O(h^2 * sigma'''/sigma) and the
rounding error O(eps / h): with h = 1e-5 both are below 1e-8, so 1e-6 is a safe tolerance where
sigma_max is simple (random complex matrices: simple with probability one, gap checked).
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.lti.timebase import Continuous
from inferctl.robust import BlockStructure, full_block
from inferctl.robust.dscale_fit import _model, dscale_log_magnitude_jac
from inferctl.robust.dstep import scaled_sigma, scaled_sigma_grad


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_gradient_matches_central_differences(seed):
    rng = np.random.default_rng(seed)
    structure = BlockStructure((full_block(1), full_block(2, 1), full_block(1, 2)))
    nf = 7
    M = rng.normal(size=(nf, structure.n_z, structure.n_w)) + 1j * rng.normal(
        size=(nf, structure.n_z, structure.n_w))
    logd = {0: rng.normal(size=nf), 1: rng.normal(size=nf)}
    sig, grads = scaled_sigma_grad(M, structure, {j: np.exp(v) for j, v in logd.items()})
    np.testing.assert_allclose(sig, scaled_sigma(M, structure, {j: np.exp(v) for j, v in logd.items()}),
                               rtol=1e-12)
    sv = np.linalg.svd(M, compute_uv=False)
    if np.min(sv[:, 0] - sv[:, 1]) < 1e-3 * np.max(sv[:, 0]):
        return  # (nearly) repeated sigma_max: no derivative to compare
    h = 1e-5
    for j in logd:
        up = {k: np.exp(v + (h if k == j else 0.0)) for k, v in logd.items()}
        dn = {k: np.exp(v - (h if k == j else 0.0)) for k, v in logd.items()}
        fd = (np.log(scaled_sigma(M, structure, up)) - np.log(scaled_sigma(M, structure, dn))) / (2 * h)
        np.testing.assert_allclose(grads[j], fd, rtol=1e-6, atol=1e-6)


def test_dscale_jacobian_matches_central_differences():
    rng = np.random.default_rng(3)
    n = 3
    theta = np.concatenate([[0.3], np.log(rng.uniform(1, 100, n)), np.log(rng.uniform(1, 100, n))])
    om = np.logspace(-1, 3, 40)
    jac = dscale_log_magnitude_jac(theta, n, om, Continuous())
    h = 1e-6
    for k in range(theta.size):
        e = np.zeros_like(theta)
        e[k] = h
        fd = (_model(theta + e, om, n) - _model(theta - e, om, n)) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, rtol=1e-6, atol=1e-8)
