"""The digital twin (SPEC stage 1, thesis Ch. 2)."""

import itertools
import math
from dataclasses import replace

import control
import numpy as np
import pytest

from helpers.twin_kexp import kexp
from inferctl.errors import DataError
from inferctl.plant import _kernel
from inferctl.plant.twin import REFERENCE_EXCITATION, DigitalTwin, TwinParams

TS = 1e-3
# Modes read from the measured FRF, thesis Fig. 2.3 and Sec. 2.3: suspension 4-5 Hz
# (translation) and 10 Hz (rotation), 35 Hz (mode 3), ~100 Hz (rotational mode 4),
# 185 Hz (mode 5), ~330 Hz (rotational mode 6), 430 Hz (mode 7).
THESIS_MODES_HZ = [4.5, 10.0, 35.0, 100.0, 185.0, 330.0, 430.0]


@pytest.fixture(scope="module")
def twin() -> DigitalTwin:
    return DigitalTwin.build()


@pytest.fixture(scope="module")
def twin_lin() -> DigitalTwin:
    return DigitalTwin.build(TwinParams().linear())


def test_modes_within_5_percent_of_thesis(twin):
    f = twin.beam_modes_hz()[:7]
    assert 4.0 <= f[0] <= 5.0
    np.testing.assert_allclose(f, THESIS_MODES_HZ, rtol=0.05)
    kinds = [k for k in twin.kinds if k != "bracket"][:7]
    assert kinds == ["translation", "rotation"] * 3 + ["translation"]
    fb = twin.modes_hz()[[k == "bracket" for k in twin.kinds]]
    assert fb.size == 1
    assert fb[0] == pytest.approx(130.0, rel=0.05)  # "nonlinear phenomenon near 130 Hz"
    assert twin.modes_hz()[-1] > 4000.0  # modes far above Nyquist (aliasing)
    assert twin.ts_s == TS
    assert twin.fs_hz == 1000.0


def _zero_crossings(twin, output, f_lo, f_hi):
    """Sign changes of Re G on (f_lo, f_hi) after removing the delay and ZOH half-sample.

    With light damping, ``G e^{j w T (d + 1/2)}`` is nearly real between resonances, and
    its sign changes exactly at the anti-resonances (Sec. 2.3: sign of the modal residues).
    """
    f = np.linspace(f_lo, f_hi, 20000)
    w = 2 * math.pi * f
    g = twin.frf(w).response(output, "u") * np.exp(1j * w * TS * (twin.params.delay_samples + 0.5))
    s = np.sign(g.real)
    return int(np.sum(s[1:] != s[:-1]))


@pytest.mark.parametrize(
    "params",
    [TwinParams(), replace(TwinParams().symmetric(), bracket_mass_kg=0.0)],
    ids=["default", "symmetric-no-bracket"],
)
def test_zero_structure_sec_2_3(params):
    twin = DigitalTwin.build(params)
    ft = twin.beam_modes_hz()[[0, 2, 4, 6]]  # translational modes 1, 3, 5, 7
    pairs = list(itertools.pairwise(ft))
    inner = [(1.03 * a, 0.97 * b) for a, b in pairs]
    # Gy collocated: one anti-resonance between every two neighbouring translational poles
    assert [_zero_crossings(twin, "y", a, b) for a, b in inner] == [1, 1, 1]
    # Gz: none between modes 1 and 3, one between modes 3 and 5
    assert [_zero_crossings(twin, "z", a, b) for a, b in inner[:2]] == [0, 1]


def test_linear_model_equals_frf(twin):
    w = 2 * math.pi * np.linspace(0.5, 499.5, 300)
    G = twin.linear_model()
    assert G.dt == TS
    ref = twin.frf(w).data
    vals = np.moveaxis(np.asarray(G(np.exp(1j * w * TS))), -1, 0)
    np.testing.assert_allclose(vals, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    Gt = twin.linear_model(f_max_hz=500.0)
    assert Gt.nstates == 2 * int(np.sum(twin.modes_hz() <= 500.0)) + 1


def test_frf_sensors_consistent_with_zy(twin):
    w = 2 * math.pi * np.array([3.0, 50.0, 250.0])
    S = twin.frf_sensors(w).data
    G = twin.frf(w).data
    u_col = S[:, :, 0] + S[:, :, 2]  # u = a1 = a3
    np.testing.assert_allclose(G[:, 0, 0], u_col[:, 1], rtol=1e-12)
    np.testing.assert_allclose(G[:, 1, 0], 0.5 * (u_col[:, 0] + u_col[:, 2]), rtol=1e-12)


def test_exact_frf_equals_empirical_frf_of_periodic_simulation(twin_lin):
    # open loop (zero controller), periodic multisine, transients decayed after 60 periods:
    # the DFT ratio on the excited lines is the exact FRF (Sec. 2.2.1, no leakage)
    n_per, n_rep = 1000, 60
    rng = np.random.default_rng(7)
    lines = np.arange(1, 500)
    t = np.arange(n_per) / n_per
    x = np.cos(2 * np.pi * lines[:, None] * t + rng.uniform(0, 2 * np.pi, lines.size)[:, None]).sum(0)
    zero = control.ss([], [], [], [[0.0]], TS)
    rec = twin_lin.run_closed_loop(zero, r_u=np.tile(x / x.std(), n_rep), seed=0)
    U = np.fft.rfft(rec.u[-n_per:])[lines]
    Y = np.fft.rfft(rec.y[-n_per:])[lines]
    Z = np.fft.rfft(rec.z[-n_per:])[lines]
    G = twin_lin.frf(2 * np.pi * lines.astype(float))
    np.testing.assert_allclose(Z / U, G.response("z", "u"), rtol=1e-8)
    np.testing.assert_allclose(Y / U, G.response("y", "u"), rtol=1e-8)


def test_closed_loop_kernel_equals_forced_response(twin_lin):
    K = kexp(twin_lin)
    K2 = control.ss(control.append(control.ss(0.3 * K), K))  # [K1 K2], K1 != K2
    K2 = control.ss(K2.A, K2.B, K2.C.sum(axis=0, keepdims=True), K2.D.sum(axis=0, keepdims=True), TS)
    n = 3000
    rng = np.random.default_rng(1)
    r = {k: 1e-5 * rng.standard_normal(n) for k in ("r_z", "r_y")}
    r["r_u"] = 0.1 * rng.standard_normal(n)
    rec = twin_lin.run_closed_loop(K2, **r, seed=0)
    cl = twin_lin.linear_closed_loop(K2)
    res = control.forced_response(cl, U=np.vstack([r["r_z"], r["r_y"], r["r_u"]]))
    for i, sig in enumerate((rec.z, rec.y, rec.u)):
        ref = res.outputs[i]
        np.testing.assert_allclose(sig, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_one_input_controller_means_k1_equals_k2(twin):
    K = kexp(twin)
    n = 2000
    rng = np.random.default_rng(2)
    rz, ry, ru = 1e-5 * rng.standard_normal(n), 1e-5 * rng.standard_normal(n), rng.standard_normal(n)
    KK = control.ss(K.A, np.hstack([K.B, K.B]), K.C, np.hstack([K.D, K.D]), TS)
    a = twin.run_closed_loop(K, rz, ry, ru, seed=5)
    b = twin.run_closed_loop(KK, rz, ry, ru, seed=5)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.sensors, b.sensors)


def test_numba_and_python_kernels_agree(twin):
    assert _kernel.HAVE_NUMBA
    K = kexp(twin)
    ru = np.random.default_rng(3).standard_normal(400)
    a = twin.run_closed_loop(K, r_u=ru, seed=11)
    b = twin.run_closed_loop(K, r_u=ru, seed=11, use_numba=False)
    np.testing.assert_allclose(a.noise_free_y, b.noise_free_y, rtol=0, atol=1e-12 * np.abs(a.y).max())
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-9 * np.abs(a.u).max())


def test_deterministic_for_seed_and_quantized(twin):
    K = kexp(twin)
    ru = np.random.default_rng(4).standard_normal(1000)
    a = twin.run_closed_loop(K, r_u=ru, seed=1)
    b = twin.run_closed_loop(K, r_u=ru, seed=1)
    c = twin.run_closed_loop(K, r_u=ru, seed=2)
    np.testing.assert_array_equal(a.y, b.y)
    assert not np.array_equal(a.y, c.y)
    q = twin.params.quantization_m
    np.testing.assert_allclose(a.sensors / q, np.round(a.sensors / q), atol=1e-6)


def test_snr_about_50_db_under_reference_excitation(twin):
    # Sec. 2.1: output SNR about 50 dB; defined as 20 log10(rms(y0)/rms(y - y0))
    ref = REFERENCE_EXCITATION
    n = round(ref["period_s"] / TS)
    lines = np.arange(int(ref["f_min_hz"]), int(ref["f_max_hz"]) + 1)
    rng = np.random.default_rng(0)
    t = np.arange(n) * TS
    x = np.cos(2 * np.pi * lines[:, None] * t + rng.uniform(0, 2 * np.pi, lines.size)[:, None]).sum(0)
    x *= ref["rms_a"] / x.std()
    rec = twin.run_closed_loop(kexp(twin), r_u=np.tile(x, 20), seed=9)
    assert rec.snr_y_db(skip=5 * n) == pytest.approx(50.0, abs=2.5)


def test_nonlinearity_is_weak_but_present(twin, twin_lin):
    K = kexp(twin)
    ru = np.random.default_rng(5).standard_normal(20000)
    a = twin.run_closed_loop(K, r_u=ru, seed=1)
    b = twin_lin.run_closed_loop(K, r_u=ru, seed=1)
    rel = np.std(a.noise_free_y - b.noise_free_y) / np.std(b.noise_free_y)
    assert 1e-4 < rel < 3e-2


def test_bad_inputs(twin):
    K = kexp(twin)
    with pytest.raises(DataError, match="equal lengths"):
        twin.run_closed_loop(K, np.zeros(10), np.zeros(11), seed=0)
    bad = np.zeros(10)
    bad[3] = np.nan
    with pytest.raises(DataError, match="NaN"):
        twin.run_closed_loop(K, r_u=bad, seed=0)
    with pytest.raises(DataError, match=r"0\.002 s differs .* 0\.001 s"):
        twin.run_closed_loop(control.ss(K.A, K.B, K.C, K.D, 2e-3), r_u=np.zeros(5), seed=0)
    with pytest.raises(DataError, match="continuous-time"):
        twin.run_closed_loop(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), r_u=np.zeros(5), seed=0)
    with pytest.raises(DataError, match="at least one"):
        twin.run_closed_loop(K, seed=0)
    with pytest.raises(DataError, match="outside the beam"):
        DigitalTwin.build(replace(TwinParams(), sensor_positions_m=(0.05, 0.25, 0.55)))
    with pytest.raises(DataError, match="Nyquist"):
        twin.frf(np.array([2 * math.pi * 600.0]))
