"""MIMO weights, four/nine-block plants and nominal designs (issue 20 item 4).

References and tolerances:

* (a) decoupled textbook problem: for ``Gs = b/(s - a)`` the four-block (Glover-McFarlane
  loop-shaping) optimum is ``gamma = sqrt(1 + X Z)`` with the scalar Riccati solutions
  ``X = (a + sqrt(a^2 + b^2))/b^2``, ``Z = a + sqrt(a^2 + b^2)`` (Skogestad & Postlethwaite 2005,
  eq. (9.66)); for ``diag(g_1, g_2)`` the MIMO problem splits and its optimum is the max of the
  two.  Tolerance: the bisection bracket ``gamma_rel_tol = 1e-6`` (times 10);
* (b) block structure: with a diagonal plant and diagonal weights the MIMO plants are the SISO
  plants of :mod:`inferctl.design.problems` interleaved; compared as transfer matrices (the
  realizations differ) to 1e-9 of the largest entry: round-off of two resolvent evaluations of
  order ~20 with weights of condition ~1e6 (integrators, Tustin);
* (c) the twin: the criteria on the exact linear model (state space, ``hinf_norm``) and on the
  twin's exact modal FRF (a different computation: closed-form resolvent, per-frequency
  formulas, no realization) at a grid that contains the state-space peak agree to 1e-6
  (``hinf_norm``'s relative accuracy is ~1e-8, model vs FRF ~1e-9, tests/plant/test_channels.py);
* static decoupling: exact algebra on a constructed ``e^{j phi} G0``, 1e-12 times ``cond(G0)``.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.mimo_nominal import design_nominal_mimo, mimo_J4, mimo_J9
from inferctl.design.mimo_problems import (
    mimo_four_block_plant,
    mimo_nine_block_plant,
    shaped_four_block_plant,
)
from inferctl.design.mimo_weights import MimoWeights, mimo_weights_for_plant, static_decoupling
from inferctl.design.problems import four_block_plant, nine_block_plant
from inferctl.design.weights import LeadLagIntegrator, Weights
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin

TS = 1e-3


# ---------------------------------------------------------------------- (a) textbook gammas
def _ncf_gamma(a: float, b: float) -> float:
    r = math.sqrt(a * a + b * b)
    return math.sqrt(1.0 + (a + r) / b**2 * (a + r))


def test_decoupled_four_block_gamma_is_the_max_of_the_siso_closed_forms():
    ab = ((1.0, 1.0), (-2.0, 3.0))
    g = [control.ss([[a]], [[b]], [[1.0]], [[0.0]]) for a, b in ab]
    want = [_ncf_gamma(a, b) for a, b in ab]          # 2.6131, 1.1341
    for gi, wi in zip(g, want, strict=True):
        r = hinfsyn(shaped_four_block_plant(gi), gamma_rel_tol=1e-6)
        assert abs(r.gamma / wi - 1) < 1e-5 and r.gamma_lower <= wi
    r = hinfsyn(shaped_four_block_plant(control.append(*g)), gamma_rel_tol=1e-6)
    assert abs(r.gamma / max(want) - 1) < 1e-5 and r.gamma_lower <= max(want)
    assert np.all(np.real(r.closed_loop_poles) < 0)


# ---------------------------------------------------------------------- (b) block structure
def _siso_plants() -> list[control.StateSpace]:
    out = []
    for k, (f, z) in enumerate(((30.0, 0.05), (80.0, 0.1))):
        w = 2 * math.pi * f
        gc = control.ss([[0.0, 1.0], [-w * w, -2 * z * w]], [[0.0], [w * w]],
                        [[1.0, 0.0], [0.8 + 0.1 * k, 1e-3]], [[0.0], [0.0]])
        out.append(control.c2d(gc, TS, "zoh"))
    return out


def _interleave(n_blocks: int, sizes: list[int]) -> list[int]:
    """Index in the MIMO signal vector of (SISO signal k, loop i): groups of n_blocks."""
    return [sum(sizes[:k]) * n_blocks + i * sizes[k] + j
            for k in range(len(sizes)) for i in range(n_blocks) for j in range(sizes[k])]


def test_diagonal_mimo_plants_are_the_interleaved_siso_plants():
    g = _siso_plants()
    loops = (LeadLagIntegrator(800.0, 20.0, 180.0, 15.0, 480.0),
             LeadLagIntegrator(300.0, 10.0, 120.0, 8.0, 400.0))
    kw = {"alpha": 0.7, "tr_fb_hz": 50.0, "beta1": 1.3, "beta2": 1.1}
    mw = MimoWeights(np.eye(2), loops, **kw)
    sw = [Weights(w1=w, **kw) for w in loops]
    # [Gz; Gy] with z = (z1, z2), y = (y1, y2), u = (u1, u2)
    Gm = control.append(g[0], g[1])[[0, 2, 1, 3], :]
    om = 2 * np.pi * np.geomspace(0.5, 450.0, 60)
    for mimo, sisos in (
        (mimo_nine_block_plant(Gm, mw, n_z=2), [nine_block_plant(g[i], sw[i]) for i in range(2)]),
        (mimo_four_block_plant(Gm, mw), [four_block_plant(g[i], sw[i]) for i in range(2)]),
    ):
        M = FrequencyResponse.from_system(mimo.sys, om).data
        S = [FrequencyResponse.from_system(s.sys, om).data for s in sisos]
        n_out, n_in = S[0].shape[1:]
        want = np.zeros_like(M)
        outs = np.array(_interleave(2, [1] * n_out)).reshape(n_out, 2)
        ins = np.array(_interleave(2, [1] * n_in)).reshape(n_in, 2)
        for i in range(2):
            want[np.ix_(range(om.size), outs[:, i], ins[:, i])] = S[i]
        assert M.shape == want.shape
        assert np.max(np.abs(M - want)) <= 1e-9 * np.max(np.abs(want))


def test_one_channel_mimo_plant_equals_the_siso_plant():
    g = _siso_plants()[0]
    w = LeadLagIntegrator(800.0, 20.0, 180.0, 15.0, 480.0)
    om = 2 * np.pi * np.geomspace(0.5, 450.0, 40)
    P = mimo_nine_block_plant(g, MimoWeights(np.eye(1), (w,)), n_z=1)
    Q = nine_block_plant(g, Weights(w1=w))
    a = FrequencyResponse.from_system(P.sys, om).data
    b = FrequencyResponse.from_system(Q.sys, om).data
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))


# ---------------------------------------------------------------------- weights
def test_static_decoupling_inverts_the_real_part_and_spans_the_null_space():
    rng = np.random.default_rng(4)
    G0 = rng.standard_normal((2, 3))
    phi = 0.3
    om = 2 * np.pi * np.array([1.0, 2.0, 3.0])
    data = np.broadcast_to(np.exp(1j * phi) * G0, (3, 2, 3)).copy()
    dec = static_decoupling(FrequencyResponse(om, data), n_lines=3)
    tol = 1e-12 * dec.condition
    assert abs(dec.phase_rad - phi) < tol and dec.imag_ratio < tol
    assert np.max(np.abs(G0 @ dec.matrix - np.eye(2))) < tol
    N = dec.null_basis
    assert N.shape == (3, 1) and np.max(np.abs(G0 @ N)) < tol
    assert abs(float((N.T @ N)[0, 0]) - 1) < tol and np.max(np.abs(dec.matrix.T @ N)) < tol  # min norm
    with pytest.raises(ShapeError, match="p <= m"):
        static_decoupling(FrequencyResponse(om, np.transpose(data, (0, 2, 1))))
    with pytest.raises(DataError, match="condition"):
        static_decoupling(FrequencyResponse(om, np.ones((3, 2, 3), dtype=complex)))


def test_loop_gains_follow_the_siso_rule_at_the_crossover():
    ct = DigitalTwin.build().with_channels("over_actuated")
    frf = ct.frf(2 * np.pi * np.arange(1.0, 500.0))
    G = ct.linear_model()
    W = mimo_weights_for_plant(frf, n_y=2, bandwidth_hz=(50.0, 70.0), model=G)
    for i, f in enumerate((50.0, 70.0)):
        w = 2 * np.pi * f
        g = np.asarray(G(np.exp(1j * w * TS)))[1:]
        gs = g @ W.w1_freqresp(np.array([w]))[0]     # continuous W1, as the SISO rule
        assert abs(abs(gs[i, i]) - 1) < 1e-9          # |w_i (Gy D)_ii| = 1
    assert W.null_basis.shape == (3, 1) and W.null_gain > 0
    with pytest.raises(DataError, match="invertible"):
        MimoWeights(np.array([[1.0], [0.0]]), W.loops[:1], np.array([[1.0], [0.0]]))


# ---------------------------------------------------------------------- (c) the twin
@pytest.fixture(scope="module")
def twin() -> DigitalTwin:
    return DigitalTwin.build()


@pytest.mark.parametrize("preset", ["a1_a3", "over_actuated"])
def test_nominal_designs_stabilize_the_twin_and_J_agrees_two_ways(twin, preset):
    ct = twin.with_channels(preset)
    q, p = ct.channels.n_performance, ct.channels.n_outputs
    W = mimo_weights_for_plant(ct.frf(2 * np.pi * np.arange(1.0, 500.0)), n_y=p)
    G = ct.linear_model()
    d = design_nominal_mimo(G, W, n_z=q, gamma_rel_tol=1e-2)
    for K in (d.K4, d.K9):
        poles = np.linalg.eigvals(np.asarray(ct.linear_closed_loop(K).A))
        assert np.max(np.abs(poles)) < 1 - 1e-6
    assert d.synthesis4.gamma * (1 + 1e-6) >= d.criteria.J4_K4
    assert d.synthesis9.gamma * (1 + 1e-6) >= d.criteria.J9_K9
    assert d.criteria.J9_K9 < d.criteria.J9_K4            # the inferential design is better
    for Ks, J in ((d.K4_s, lambda G_, K_: mimo_J4(G_, W, K_)),
                  (d.K9_s, lambda G_, K_: mimo_J9(G_, W, K_, n_z=q)),
                  (d.K4_s9, lambda G_, K_: mimo_J9(G_, W, K_, n_z=q))):
        ss = J(G, Ks)
        f = np.unique(np.concatenate([np.geomspace(1.0, 499.0, 300), [ss.peak_hz]]))
        fr = J(ct.frf(2 * np.pi * f), Ks)
        assert ss.method == "hinf_norm" and fr.method == "frd"
        assert abs(fr.value / ss.value - 1) < 1e-6
