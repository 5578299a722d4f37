"""Model-set bands (thesis App. B, Fig. 6.10-6.12).

References: closed forms of App. B (eq. B.4-B.7) and of Example B.1; Monte Carlo sampling of
perturbations in the set (every sampled plant must lie in the exact band, and the extremes of
the samples must approach the exact bounds).
"""

from __future__ import annotations

import numpy as np
import pytest
from _vsetup import grid_rad_s

from inferctl.validate.bands import disc_band, inverse_band, model_set_bands, moebius_disc
from inferctl.validate.youla import plant_from_delta, youla_grid


def test_disc_band_closed_form():
    b = disc_band(np.array([3 + 4j]), np.array([1.0]))
    assert b.mag_min[0] == pytest.approx(4.0) and b.mag_max[0] == pytest.approx(6.0)
    mid, half = np.arctan2(4, 3), np.arcsin(1 / 5)
    assert b.phase_min[0] == pytest.approx(mid - half) and b.phase_max[0] == pytest.approx(mid + half)
    cov = disc_band(np.array([1 + 0j]), np.array([2.0]))  # covers the origin: no phase bound
    assert cov.mag_min[0] == 0.0 and np.isnan(cov.phase_min[0])


def test_example_b1_inverse():
    """Example B.1: D = -1 + j, gamma = 1; the inverse of the disc is the disc of the Moebius map."""
    d = np.array([-1 + 1j])
    band = inverse_band(disc_band(d, np.array([1.0])))
    c, r, ok = moebius_disc(np.ones(1, complex), np.zeros(1, complex), d, np.ones(1, complex))
    assert ok[0]
    # |D| in [sqrt2 - 1, sqrt2 + 1]: |1/D| in [1/(sqrt2+1), 1/(sqrt2-1)], same as the image disc
    assert band.mag_min[0] == pytest.approx(1 / (np.sqrt(2) + 1))
    assert band.mag_max[0] == pytest.approx(1 / (np.sqrt(2) - 1))
    assert abs(c[0]) - r[0] == pytest.approx(band.mag_min[0])
    assert abs(c[0]) + r[0] == pytest.approx(band.mag_max[0])
    _, _, ok2 = moebius_disc(np.ones(1, complex), np.zeros(1, complex), d, 2 * np.ones(1, complex))
    assert not ok2[0]  # gamma = 2 covers the origin: the image is unbounded


def test_moebius_image_by_sampling():
    rng = np.random.default_rng(1)
    A, B, C, D = (rng.standard_normal(5) + 1j * rng.standard_normal(5) for _ in range(4))
    C = C + 3 * np.exp(1j * np.angle(C))  # |C| > |D| mostly
    c, r, ok = moebius_disc(A, B, C, D)
    u = np.exp(1j * np.linspace(0, 2 * np.pi, 400))
    for k in np.flatnonzero(ok):
        f = (A[k] + B[k] * u) / (C[k] + D[k] * u)
        np.testing.assert_allclose(np.abs(f - c[k]), r[k], rtol=1e-10)


def test_bands_contain_sampled_plants(dy_c):
    w = grid_rad_s(40)
    g = youla_grid(dy_c, w)
    gu, gz = 0.05 * np.ones(40), 0.2 * np.abs(g.Nz)
    bands = model_set_bands(g, gu, gz)
    rng = np.random.default_rng(2)
    n = 4000
    du = gu[:, None] * np.sqrt(rng.uniform(0, 1, (40, n))) * np.exp(2j * np.pi * rng.uniform(0, 1, (40, n)))
    dz = gz[:, None] * np.sqrt(rng.uniform(0, 1, (40, n))) * np.exp(2j * np.pi * rng.uniform(0, 1, (40, n)))
    # boundary samples to reach the extremes
    du[:, : n // 2] = gu[:, None] * np.exp(2j * np.pi * rng.uniform(0, 1, (40, n // 2)))
    dz[:, : n // 2] = gz[:, None] * np.exp(2j * np.pi * rng.uniform(0, 1, (40, n // 2)))
    G = np.stack([plant_from_delta(g, dz[:, j], du[:, j]).data[:, :, 0] for j in range(n)], axis=2)
    for row, name in enumerate(("Gz", "Gy")):
        ex, ap = bands.exact[name], bands.appendix_b[name]
        mag = np.abs(G[:, row])
        assert np.all(mag >= ex.mag_min[:, None] * (1 - 1e-9))
        assert np.all(mag <= ex.mag_max[:, None] * (1 + 1e-9))
        # exact bounds are attained (to the sampling resolution) and inside App. B's
        assert np.all(mag.max(axis=1) >= ex.mag_max * 0.99)
        assert np.all(ex.mag_max <= ap.mag_max * (1 + 1e-12))
        assert np.all(ex.mag_min >= ap.mag_min * (1 - 1e-12))
        # phases are reported around the nominal's unwrapped phase
        ph = np.unwrap(np.angle(ex.nominal))[:, None] + np.angle(G[:, row] / ex.nominal[:, None])
        fin = np.isfinite(ex.phase_min)
        assert np.sum(fin) >= 20
        assert np.all(ph[fin] >= ex.phase_min[fin, None] - 1e-9)
        assert np.all(ph[fin] <= ex.phase_max[fin, None] + 1e-9)
    # Gz: independent numerator and denominator, App. B is exact
    np.testing.assert_allclose(bands.exact["Gz"].mag_max, bands.appendix_b["Gz"].mag_max, rtol=1e-9)
    np.testing.assert_allclose(bands.exact["Gz"].phase_min, bands.appendix_b["Gz"].phase_min,
                               rtol=1e-9, atol=1e-12, equal_nan=True)
    # Gy: the same Delta_u above and below the line; App. B is strictly conservative
    assert np.all(bands.appendix_b["Gy"].mag_max > bands.exact["Gy"].mag_max)
