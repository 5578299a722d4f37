"""Deterministic disturbance model (thesis Def. 6.2, eq. 6.29-6.34, 6.39).

Reference: Monte Carlo.  Synthetic periodic records with a known noise-free part (outputs
proportional to the excitation, so the true column is a known constant) and correlated white
Gaussian noise: the DFT of each period is then circular complex normal (Def. 6.2), and the
chi-square statement of eq. (6.31) says that each rotated component of the averaged noise lies
within its radius with probability ``p``.  The estimated covariance (finite ``M``) makes the
true coverage slightly lower; the issue asks for agreement within two percentage points.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from _vsetup import evaluate
from scipy import stats

from inferctl.design.kexp import KEXP_PARAMS, design_kexp
from inferctl.errors import DataError
from inferctl.experiment.datasets import run_experiment
from inferctl.experiment.frf import closed_loop_frf
from inferctl.experiment.multisine import design_multisine
from inferctl.experiment.protocol import SignalRecord
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.validate.disturbance import (
    chi2_radius_factor,
    disturbance_model,
    validation_data,
    validation_data_from_record,
)

TS = 1e-3
GAINS = np.array([0.5, 1.0, -0.3])  # true column [z; y; u] / r_u
MIX = np.array([[0.6, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, -0.5, 0.05]])  # noise of z, y, u


def _record(ms, n_periods: int, seed: int, noise: float = 0.02) -> SignalRecord:
    r = ms.signal(n_periods)
    e = np.random.default_rng(seed).standard_normal((3, r.size))
    z, y, u = GAINS[:, None] * r + noise * (MIX @ e)
    zeros = np.zeros_like(r)
    return SignalRecord(TS, zeros, zeros, r, u, y, z)


def _raw(rec: SignalRecord, **changes: np.ndarray) -> SimpleNamespace:
    """An unvalidated record-like object with some signals replaced."""
    fields = {k: getattr(rec, k) for k in ("ts_s", "r_z", "r_y", "r_u", "u", "y", "z")}
    return SimpleNamespace(**(fields | changes))


@pytest.fixture(scope="module")
def ms():
    return design_multisine(ts_s=TS, period_s=0.2, rms=1.0, seed=3)


def test_chi2_factor_closed_form():
    # chi2 with 2 dof: quantile -2 ln(1 - p); radius factor sqrt(-ln(1 - p))
    assert chi2_radius_factor(0.99) == pytest.approx(np.sqrt(-np.log(0.01)), rel=1e-12)
    assert chi2_radius_factor(0.99, 2, simultaneous=True) == pytest.approx(
        np.sqrt(-np.log(1 - 0.99**0.5)), rel=1e-12)


def test_monte_carlo_coverage(ms):
    """Per-component coverage ~ p; box coverage ~ p^n, or p with simultaneous=True."""
    p = 0.99
    hits_c, hits_box, hits_sim = [], [], []
    for seed in range(6):
        d = validation_data_from_record(_record(ms, 102, seed), ms, "mc", n_transient=2)
        noise = d.column[:, 1:] - GAINS[None, 1:]
        dm = disturbance_model(d, ("y", "u"), probability=p)
        inside = dm.contains(noise)
        hits_c.append(inside.ravel())
        hits_box.append(np.all(inside, axis=1))
        dsim = disturbance_model(d, ("y", "u"), probability=p, simultaneous=True)
        hits_sim.append(np.all(dsim.contains(noise), axis=1))
        dz = disturbance_model(d, ("z",), probability=p)
        hits_c.append(dz.contains(d.column[:, :1] - GAINS[0]).ravel())
    assert abs(np.mean(np.concatenate(hits_c)) - p) < 0.02
    assert abs(np.mean(np.concatenate(hits_box)) - p**2) < 0.02
    assert abs(np.mean(np.concatenate(hits_sim)) - p) < 0.02


def test_sqrt_m_averaging(ms):
    """Eq. (6.39): averaging 4x more periods halves the radius (median over frequency)."""
    d1 = validation_data_from_record(_record(ms, 52, 1), ms, "m50", n_transient=2)
    d4 = validation_data_from_record(_record(ms, 202, 2), ms, "m200", n_transient=2)
    r1 = disturbance_model(d1, ("z",)).radius[:, 0]
    r4 = disturbance_model(d4, ("z",)).radius[:, 0]
    assert np.median(r1 / r4) == pytest.approx(2.0, rel=0.05)
    # the expected radius: sqrt(var / M) * chi2 factor, var of one period's DFT known exactly
    n_per = ms.period_samples
    var_z = 0.02**2 * np.sum(MIX[0] ** 2) * n_per / np.abs(ms.spectrum()) ** 2
    want = chi2_radius_factor(0.99) * np.sqrt(var_z / 200)
    assert np.median(r4 / want) == pytest.approx(1.0, rel=0.05)


def test_rank_deficient_covariance_is_valid(ms):
    """A noise-free combination of rows (here u = -0.5 y exactly) gives a zero eigenvalue."""
    r = ms.signal(12)
    e = 0.02 * np.random.default_rng(0).standard_normal(r.size)
    zeros = np.zeros_like(r)
    rec = SignalRecord(TS, zeros, zeros, r, -0.5 * (r + e), r + e, 0.5 * r)
    d = validation_data_from_record(rec, ms, "rank1", n_transient=2)
    dm = disturbance_model(d, ("y", "u"))
    assert np.all(dm.eigenvalues[:, 1] <= 1e-20 * dm.eigenvalues[:, 0])
    dz = disturbance_model(d, ("z",))  # noise-free row: zero radius (to rounding), no error
    assert np.all(dz.radius[:, 0] <= 1e-14 * np.abs(d.column[:, 0]))


def test_frf_and_record_paths_agree(ms):
    rec = _record(ms, 12, 5)
    a = validation_data_from_record(rec, ms, "a", n_transient=2)
    b = validation_data(closed_loop_frf(rec, ms, n_transient=2, periodicity="ignore"), ms, "b")
    np.testing.assert_allclose(a.column, b.column, rtol=1e-12)
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-10, atol=1e-30)


def test_bad_inputs(ms):
    rec = _record(ms, 5, 0)
    with pytest.raises(DataError, match="at least 2"):
        validation_data_from_record(rec, ms, "short", n_transient=4)
    other = design_multisine(ts_s=TS, period_s=0.2, f_min_hz=10.0, rms=1.0, seed=3)
    with pytest.raises(DataError, match="off the multisine's grid"):
        validation_data_from_record(rec, other, "offgrid", n_transient=1)
    frf = closed_loop_frf(rec, ms, n_transient=1, periodicity="ignore")
    with pytest.raises(DataError, match="does not match its excitation"):
        validation_data(frf, other, "grid")
    with pytest.raises(DataError, match="unequal lengths"):
        validation_data_from_record(_raw(rec, y=rec.y[:-1]), ms, "len", n_transient=1)
    bad = rec.z.copy()
    bad[7] = np.nan
    with pytest.raises(DataError, match="NaN"):
        validation_data_from_record(_raw(rec, z=bad), ms, "nan", n_transient=1)
    with pytest.raises(DataError, match="probability"):
        chi2_radius_factor(1.0)


def test_twin_noise_coverage():
    """Small twin check: the averaged noise of a twin experiment (nonlinearity off) lies inside
    the 99 % disturbance model at about 99 % of the (frequency, component) pairs, the truth being
    the twin's exact closed loop ``[Gz S; Gy S; S]``."""


    twin = DigitalTwin.build(replace(TwinParams(), bracket_k3_n_m3=0.0))
    g = twin.frf(2 * np.pi * np.geomspace(1.0, 400.0, 300))
    k = design_kexp(g["y", "u"], params=KEXP_PARAMS, crossover_hz=11.0, ts_s=twin.ts_s)
    msx = design_multisine(ts_s=twin.ts_s, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms=1.25,
                           seed=11)
    hits = []
    for seed in (1, 2):
        res = run_experiment(twin, k.K_discrete, msx, n_periods=70, n_transient=10, seed=seed)
        d = validation_data(res.frf, msx, "twin")
        G = twin.frf(d.omega_rad_s).data[:, :, 0]
        K = evaluate(k.K_discrete, d.omega_rad_s).data[:, 0, 0]
        S = 1 / (1 + K * G[:, 1])
        truth = np.stack([G[:, 0] * S, G[:, 1] * S, S], axis=1)
        dm = disturbance_model(d, ("z", "y", "u"))
        hits.append(dm.contains(d.column - truth).ravel())
    cov = float(np.mean(np.concatenate(hits)))
    # finite M = 60: with the estimated variance the statistic is F(2, 2 (M - 1)) distributed
    expected = stats.f.cdf(chi2_radius_factor(0.99) ** 2, 2, 2 * 59)
    assert abs(cov - 0.99) < 0.02 and abs(cov - expected) < 0.02
