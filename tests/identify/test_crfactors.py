"""Control-relevant factors, eq. (4.8): identities, covariance propagation, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.errors import DataError, ShapeError
from inferctl.identify import control_relevant_factors, coprime_factors_ss, model_factors
from inferctl.lti.frd import FrequencyResponse


def test_data_factors_equal_model_factors_of_true_plant(beam_case):
    # eq. (4.8): [G; 1](De + Ne2 V2^-1 Gy)^-1 == [Gz S; Gy S; S] De^-1 because Ne2 = De K V2
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    mf = model_factors(beam_case.G, beam_case.De, beam_case.Ne2, 1.0)
    scale = np.max(np.abs(mf.data))
    assert np.max(np.abs(fac.data.data - mf.data)) / scale < 1e-10
    assert fac.data.outputs == ("Nz", "Ny", "D")
    assert fac.n_out == 2 and fac.n_u == 1
    np.testing.assert_allclose(fac.W, np.diag([1.25, 1, 1]))


def test_state_space_factors_match_grid_factors(beam_case):
    ss = coprime_factors_ss(beam_case.G, beam_case.De_ss, beam_case.Ne2_ss, 1.0)
    on_grid = FrequencyResponse.from_system(ss, beam_case.omega)
    mf = model_factors(beam_case.G, beam_case.De, beam_case.Ne2, 1.0)
    assert np.max(np.abs(on_grid.data - mf.data)) / np.max(np.abs(mf.data)) < 1e-7
    # the factors are stable: K_exp stabilizes G (Sec. 4.3, [36])
    assert np.max(np.abs(ss.poles())) < 1.0


def test_covariance_propagation_against_monte_carlo(beam_case):
    rng = np.random.default_rng(1)
    sel = np.arange(0, 499, 50)
    X = beam_case.cl.data[sel]
    De = FrequencyResponse(beam_case.omega[sel], beam_case.De.data[sel], timebase=beam_case.De.timebase)
    # circular complex noise with a random per-frequency covariance (3 x 3)
    Lc = 0.05 * (rng.standard_normal((sel.size, 3, 3)) + 1j * rng.standard_normal((sel.size, 3, 3)))
    cov = Lc @ np.conj(np.swapaxes(Lc, 1, 2))
    cl = FrequencyResponse(beam_case.omega[sel], X, ("z", "y", "u"), ("r_u",), De.timebase, cov)
    fac = control_relevant_factors(cl, De)
    n_mc = 4000
    shape = (n_mc, sel.size, 3)
    e = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    noise = np.einsum("kij,mkj->mki", Lc, e)
    F_mc = (X[None, :, :, 0] + noise) / De.data[None, :, 0, 0][:, :, None]
    dev = F_mc - fac.data.data[None, :, :, 0]
    cov_mc = np.einsum("mki,mkj->kij", dev, np.conj(dev)) / n_mc
    var_mc = np.real(np.diagonal(cov_mc, axis1=1, axis2=2))
    var_th = np.real(np.diagonal(fac.data.covariance, axis1=1, axis2=2))
    np.testing.assert_allclose(var_mc, var_th, rtol=0.2)
    off = np.abs(cov_mc[:, 0, 1] - fac.data.covariance[:, 0, 1])
    assert np.all(off <= 0.2 * np.sqrt(var_th[:, 0] * var_th[:, 1]))


def test_bad_inputs(beam_case):
    with pytest.raises(ShapeError, match="W must be 3x3"):
        control_relevant_factors(beam_case.cl, beam_case.De, W=[1, 1])
    other = FrequencyResponse(beam_case.omega[:10], beam_case.De.data[:10], timebase=beam_case.De.timebase)
    with pytest.raises(DataError, match="grids do not match"):
        control_relevant_factors(beam_case.cl, other)
    with pytest.raises(ShapeError, match="r_u"):
        control_relevant_factors(beam_case.cl.with_data(beam_case.cl.data[:, :, [0, 0]]), beam_case.De)
