"""Configurable channels of the twin (issue 20, item 1): exact MIMO FRF, linear model, closed loop."""

import control
import numpy as np
import pytest

from helpers.twin_kexp import kexp, kexp_per_loop
from inferctl.errors import DataError, ShapeError
from inferctl.plant.channels import (
    CHANNEL_PRESETS,
    Channels,
    Combination,
    PointMotion,
    channels_from_mapping,
)
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.plant.twin_channels import ChannelTwin

TS = 1e-3
W = 2 * np.pi * np.array([1.0, 4.5, 10.0, 20.0, 35.0, 100.0, 130.0, 185.0, 330.0, 430.0, 499.0])


@pytest.fixture(scope="module")
def twin() -> DigitalTwin:
    return DigitalTwin.build()


@pytest.fixture(scope="module")
def twin_sym() -> DigitalTwin:
    return DigitalTwin.build(TwinParams().symmetric().linear())


# ---------------------------------------------------------------------- SISO: bit-identical
def test_siso_preset_is_the_twins_arithmetic_bit_for_bit(twin):
    ct = twin.with_channels("siso")
    w = 2 * np.pi * np.arange(1.0, 500.0)
    a, b = twin.frf(w), ct.frf(w)
    assert np.array_equal(a.data, b.data)
    assert (a.outputs, a.inputs) == (b.outputs, b.inputs) == (("z", "y"), ("u",))
    g1, g2 = twin.linear_model(), ct.linear_model()
    for k in "ABCD":
        assert np.array_equal(np.asarray(getattr(g1, k)), np.asarray(getattr(g2, k))), k
    g1, g2 = twin.linear_model(f_max_hz=600.0), ct.linear_model(f_max_hz=600.0)
    assert np.array_equal(np.asarray(g1.A), np.asarray(g2.A))
    K = kexp(twin)
    # the twin's one-input convention is K1 = K2 = K; a ChannelTwin's p-input controller is pure
    # feedback (K1 = 0), so the SISO loop is given as [K K]
    B, D = np.asarray(K.B), np.asarray(K.D)
    K12 = control.ss(np.asarray(K.A), np.hstack([B, B]), np.asarray(K.C), np.hstack([D, D]), TS)
    c1, c2 = twin.linear_closed_loop(K), ct.linear_closed_loop(K12)
    for k in "ABCD":
        assert np.array_equal(np.asarray(getattr(c1, k)), np.asarray(getattr(c2, k))), k


def test_siso_run_matches_the_siso_kernel(twin):
    # Same noise (same seed, same generator), same loop; the kernels differ only in the order
    # of floating-point sums (fastmath, the controller's Schur form), so u agrees to rounding
    # amplified by the loop (~1e-11 of max|u|), and the quantized sensors agree exactly except
    # where a rounding difference crosses a quantization threshold (probability ~1e-11 per sample).
    K = kexp(twin)
    ru = 0.5 * np.random.default_rng(0).standard_normal(4000)
    r1 = twin.run_closed_loop(K, r_u=ru, seed=3)
    r2 = twin.with_channels("siso").run_closed_loop(K, r_u=ru[:, None], seed=3)
    assert np.max(np.abs(r1.u - r2.u[:, 0])) <= 1e-9 * np.max(np.abs(r1.u))
    assert np.array_equal(r1.y, r2.y[:, 0])
    assert np.array_equal(r1.z, r2.z[:, 0])
    assert np.array_equal(r1.sensors, r2.sensors)


# ---------------------------------------------------------------------- MIMO exact FRF
@pytest.mark.parametrize("preset", ["a1_a3", "over_actuated"])
def test_mimo_frf_equals_python_control_on_the_linear_model(twin, preset):
    # Independent route: python-control evaluates C (zI - A)^{-1} B of the state-space model
    # (dense resolvent, delay states included); the FRF uses the 2x2 modal blocks in closed
    # form.  Both are exact in exact arithmetic; the tolerance 1e-9 of each column's peak
    # covers the rounding of a resolvent with modes damped at 0.8 % (condition ~ 1/(2 zeta)
    # per mode, times the 2 n_modes + m states).
    ct = twin.with_channels(preset)
    G = ct.frf(W)
    ss = ct.linear_model()
    ref = np.moveaxis(np.asarray(ss(np.exp(1j * W * TS))), 2, 0)   # (F, q + p, m)
    assert G.shape == (3, ct.channels.n_inputs)
    assert G.outputs == ("z", "s1", "s3") and G.inputs == ct.input_names
    peak = np.max(np.abs(ref), axis=0)
    assert np.all(np.abs(G.data - ref) <= 1e-9 * peak)


@pytest.mark.parametrize("preset", ["a1_a3", "over_actuated"])
def test_mimo_frf_is_superposition_of_single_inputs(twin, preset):
    # Column j of the MIMO FRF is the response to input j alone (a one-input selection), and
    # it is C_y G_s T_u of the twin's 3x3 actuator-to-sensor FRF (frf_sensors): linearity.
    ct = twin.with_channels(preset)
    ch = ct.channels
    G = ct.frf(W).data
    Gs = twin.frf_sensors(W).data                             # (F, s, a)
    rows = np.vstack([[0.0, 1.0, 0.0], ch.output_matrix])   # z = s2, then y
    mix = np.einsum("os,fsa,ai->foi", rows, Gs, ch.input_matrix)
    for j, c in enumerate(ch.inputs):
        one = twin.with_channels(Channels("one", (c,), ch.outputs, ch.performance)).frf(W).data
        assert np.array_equal(one[:, :, 0], G[:, :, j])
    assert np.all(np.abs(G - mix) <= 1e-12 * np.max(np.abs(G), axis=0))


def test_collocated_frf_is_symmetric_when_gains_are_one(twin_sym, twin):
    # Modal expansion with mass-normalized modes: G_ij(z) = k_f sum_r W_r(x_s,i) W_r(x_a,j) h_r(z),
    # with h_r the ZOH-discretized mode (same for every position), so with sensors on the
    # actuators (symmetric twin: nominal positions, unit gains) G_ij = G_ji (Maxwell-Betti
    # reciprocity).  Equal up to the rounding of the sums (1e-12 of the peak).
    Gs = twin_sym.frf_sensors(W).data
    assert np.all(np.abs(Gs - np.swapaxes(Gs, 1, 2)) <= 1e-12 * np.max(np.abs(Gs)))
    G2 = twin_sym.with_channels("a1_a3").frf(W).data[:, 1:, :]    # [s1; s3] from [a1, a3]
    assert np.all(np.abs(G2[:, 0, 1] - G2[:, 1, 0]) <= 1e-12 * np.max(np.abs(G2)))
    # the default twin's 3 % actuator and 1 % sensor gain spread breaks it by about that much
    Gd = twin.with_channels("a1_a3").frf(W[:1]).data[0, 1:, :]
    ratio = abs(Gd[0, 1] / Gd[1, 0])
    expected = (1.01 * 0.97) / (0.99 * 1.03)   # s1 a3 over s3 a1 (positions ~1 mm off)
    assert abs(ratio - expected) < 0.01


def test_point_motion_is_the_mode_shape_at_the_point(twin_sym):
    # Translation at a sensor position of the symmetric twin (unit gains) is that sensor; the
    # rotation is the derivative of the translation: central difference with h = 0.1 mm inside
    # one 10 mm Hermite element (cubic), error h^2/6 |w'''| / |w'| ~ 1e-9 relative.
    h = 1e-4
    perf = (PointMotion("w1", "translation", 0.05), PointMotion("th", "rotation", 0.30),
            PointMotion("wp", "translation", 0.30 + h), PointMotion("wm", "translation", 0.30 - h))
    ch = Channels("pts", (Combination("a1", (1, 0, 0), "A"),),
                  (Combination("s1", (1, 0, 0), "m"),), perf)
    G = twin_sym.with_channels(ch).frf(W).data[:, :, 0]
    assert np.all(np.abs(G[:, 0] - G[:, 4]) <= 1e-12 * np.abs(G[:, 4]).max())
    fd = (G[:, 2] - G[:, 3]) / (2 * h)
    assert np.all(np.abs(G[:, 1] - fd) <= 1e-6 * np.abs(G[:, 1]).max())
    assert ch.units == {"a1": "A", "s1": "m", "w1": "m", "th": "rad", "wp": "m", "wm": "m"}


# ---------------------------------------------------------------------- MIMO closed loop
def test_mimo_run_on_linear_twin_matches_linear_closed_loop(twin_sym):
    # Oracle: python-control's forced_response of the linear closed loop (the twin without
    # noise, quantization, bracket nonlinearity); the kernel steps the same equations, so they
    # agree to rounding (1e-9 of the peak over 1500 samples of a lightly damped loop).
    tw = DigitalTwin.build(TwinParams().linear())
    ct = tw.with_channels("a1_a3")
    Kdiag = kexp_per_loop(tw, "a1_a3")
    cl = ct.linear_closed_loop(Kdiag)
    assert np.max(np.abs(cl.poles())) < 1.0                     # diag(K_exp) stabilizes it
    n = 1500
    ru = 0.3 * np.random.default_rng(1).standard_normal((n, 2))
    ry = 1e-5 * np.random.default_rng(2).standard_normal((n, 2))
    rec = ct.run_closed_loop(Kdiag, r_y=ry, r_u=ru, seed=0)
    U = np.vstack([np.zeros((1, n)), ry.T, ru.T])
    out = control.forced_response(cl, T=np.arange(n) * TS, U=U).outputs   # [z, s1, s3, a1, a3]
    for sig, rows in ((rec.z, [0]), (rec.y, [1, 2]), (rec.u, [3, 4])):
        ref = out[rows].T
        assert np.max(np.abs(sig - ref)) <= 1e-9 * np.max(np.abs(ref))
    assert rec.input_names == ("a1", "a3") and rec.output_names == ("s1", "s3")


def test_over_actuated_controller_of_size_m_by_p(twin):
    ct = twin.with_channels("over_actuated")
    K32 = kexp_per_loop(twin, "a1_a3")              # 2 outputs: too few for m = 3
    Kfull = kexp_per_loop(twin, "over_actuated")    # a1 <- s1, a3 <- s3; a2 gets no feedback
    assert np.max(np.abs(ct.linear_closed_loop(Kfull).poles())) < 1.0
    ru = 0.2 * np.random.default_rng(3).standard_normal((2000, 3))
    rec = ct.run_closed_loop(Kfull, r_u=ru, seed=1)
    assert rec.u.shape == (2000, 3) and rec.y.shape == (2000, 2) and rec.z.shape == (2000, 1)
    with pytest.raises(ShapeError, match="m = 3 outputs"):
        ct.run_closed_loop(K32, r_u=ru, seed=1)
    with pytest.raises(ShapeError, match=r"r_u must have shape \(n_samples, 3\)"):
        ct.run_closed_loop(Kfull, r_u=ru[:, :2], seed=1)


# ---------------------------------------------------------------------- selections and errors
def test_presets_and_mapping():
    s = CHANNEL_PRESETS["siso"]
    assert s.input_matrix.tolist() == [[1.0], [0.0], [1.0]]
    assert s.output_matrix.tolist() == [[0.5, 0.0, 0.5]] and s.is_siso
    ch = channels_from_mapping({"inputs": ["a1", "a3"], "outputs": ["s1", "s3"],
                                "performance": ["s2"]})
    assert ch.input_matrix.tolist() == CHANNEL_PRESETS["a1_a3"].input_matrix.tolist()
    assert channels_from_mapping("over_actuated") is CHANNEL_PRESETS["over_actuated"]


@pytest.mark.parametrize(("table", "match"), [
    ("mimo", "unknown channel preset 'mimo'"),
    ({"inputs": ["a4"], "outputs": ["s1"], "performance": ["s2"]}, r"unknown channel 'a4'"),
    ({"inputs": ["a1", "a1"], "outputs": ["s1"], "performance": ["s2"]}, "names must be unique"),
    ({"inputs": ["a1", {"name": "b", "weights": [2, 0, 0]}], "outputs": ["s1"],
      "performance": ["s2"]}, "input 'b' is a linear combination of"),
    ({"inputs": [{"name": "b", "weights": [0, 0, 0]}], "outputs": ["s1"], "performance": ["s2"]},
     "weights are all zero"),
    ({"inputs": ["a1"], "outputs": [], "performance": ["s2"]}, "non-empty list"),
    ({"inputs": ["a1"], "outputs": ["s1"], "performance": [{"name": "r", "kind": "twist",
                                                             "x_m": 0.1}]}, "kind must be"),
    ({"inputs": ["a1"], "outputs": ["s1"], "performance": ["s2"], "gain": 1}, "unknown key"),
])
def test_bad_selections_raise_one_line_errors(table, match):
    with pytest.raises(DataError, match=match):
        channels_from_mapping(table)


def test_point_outside_the_beam_raises(twin):
    ch = Channels("x", (Combination("a1", (1, 0, 0), "A"),), (Combination("s1", (1, 0, 0), "m"),),
                  (PointMotion("far", "translation", 0.7),))
    with pytest.raises(DataError):
        ChannelTwin(twin, ch)
