"""Skewed-mu D-K with full blocks on the MIMO model set (issue 20 item 5, step 5).

(a) Two identical decoupled loops.  The MIMO problem is then ``P0 (x) I_2`` up to a permutation
of the channels, and the structure's full blocks are ``Delta_0 (x) I_2``-compatible: the D-scaled
upper bound of ``M0 (x) I_2`` with scalar-times-identity scales is that of ``M0`` (the same
``d``), and ``Delta = Delta_0 (x) I_2`` reaches the SISO lower bound, so ``J_WC`` of the diagonal
controller ``diag(K0, K0)`` on the MIMO set equals ``J_WC(K0)`` of the one-loop problem (the
max of two equal SISO values) to the bound's stopping tolerance (centers rtol 1e-6, times 10).
The D-K steps are equivariant too (the Riccati solutions of ``P0 (x) I`` are ``X0 (x) I``, the
optimal D per frequency is the SISO one): the first K-step's level equals the SISO one to the
bisection tolerance ``gamma_rel_tol`` (1e-3, both sides: 2e-3), and the first controller's
``J_WC`` the SISO one to the same order (5e-3).  Later iterations are equal only in exact
arithmetic: the D-fit order choice compares losses with relative margins, and two runs that
start 1e-3 apart are not bounded by a tolerance (measured: 3 iterations, 0.9 % apart), so the
test stops after one D-K iteration (K-step, analysis, D-step).  (For two
*different* loops a full block may couple them and ``J_WC`` can exceed the max of the SISO
values: the identical case is the one with a closed-form reference.)
The reference is the same library at ``m = p = q = 1``, whose plants equal the SISO code's
(tests/design/test_mimo_design.py, tests/validate/test_mimo_consistent.py).

The state-space robust plants against the per-frequency assembly of
:func:`inferctl.robust.mimo_analysis.mimo_robust_response` (two independent assemblies of the
same equations): ``1e-9`` relative after moving the weights and block scales (rounding).
"""

from __future__ import annotations

import math

import control
import numpy as np

from inferctl.design.mimo_weights import MimoWeights
from inferctl.design.weights import LeadLagIntegrator
from inferctl.lti.frd import FrequencyResponse
from inferctl.robust.dk import DKOptions, closed_loop_response
from inferctl.robust.mimo_analysis import balance_blocks, mimo_robust_response, mimo_worst_case
from inferctl.robust.mimo_design import MimoRobustOptions, design_robust_mimo
from inferctl.robust.mimo_plants import mimo_robust_plants
from inferctl.validate.mimo_youla import mimo_youla_grid

TS = 1e-3


def _loop() -> tuple[control.StateSpace, control.StateSpace, LeadLagIntegrator]:
    w = 2 * math.pi * 30.0
    gc = control.ss([[0.0, 1.0], [-w * w, -2 * 0.05 * w]], [[0.0], [w * w]],
                    [[1.0, 0.0], [0.8, 1e-3]], [[0.0], [0.0]])
    g = control.c2d(gc, TS, "zoh")  # u -> [z; y]
    k0 = control.ss([[0.9]], [[1.0]], [[0.05]], [[0.5]], TS)  # stabilizing K_exp
    return g, k0, LeadLagIntegrator(150.0, 10.0, 90.0, 8.0, 400.0)


def _two_loops(sys: control.StateSpace, n_out: int, n_in: int) -> control.StateSpace:
    """``sys (x) I_2`` with the signals grouped by kind: outputs/inputs interleaved per loop."""
    big = control.append(sys, sys)
    outs = [i + k * n_out for i in range(n_out) for k in range(2)]
    ins = [j + k * n_in for j in range(n_in) for k in range(2)]
    A, B, C, D = big.A, big.B, big.C, big.D
    return control.ss(A, B[:, ins], C[outs], D[np.ix_(outs, ins)], sys.dt)


KW = {"alpha": 0.7, "tr_fb_hz": 40.0, "beta1": 1.2, "beta2": 1.1}
OM = 2 * np.pi * np.geomspace(1.0, 450.0, 40)
WZ, WU = 0.03, 0.04


def test_state_space_set_equals_the_per_frequency_assembly():
    g, k0, lw = _loop()
    G, K = _two_loops(g, 2, 1), _two_loops(k0, 1, 1)
    W = MimoWeights(np.eye(2), (lw, lw), **KW)
    Ks = control.ss([[0.5]], [[1.0, -1.0]], [[0.2]], [[0.1, 0.3]], TS)
    Ks9 = _two_loops(Ks, 1, 2)  # inputs [r_z1, r_z2, e_y1, e_y2]
    wz = control.ss([[0.3]], [[1.0]], [[0.02]], [[0.05]], TS)
    pl = mimo_robust_plants(G, K, 2, W, wz, WU, block_scales=(3.0, 0.2))
    grid = mimo_youla_grid(G, K, 2, OM)
    wzf = FrequencyResponse.from_system(wz, OM).data[:, 0, 0]
    M = np.array(closed_loop_response(pl.P9, Ks9, OM))
    rs, cs = pl.st9.row_slices(), pl.st9.col_slices()
    for j, f in enumerate((wzf / 3.0, np.full(OM.size, WU / 0.2))):
        M[:, rs[j], :] *= f[:, None, None]
        M[:, :, cs[j]] /= f[:, None, None]
    ref = mimo_robust_response(grid, W, Ks9, wzf, WU, problem="nine")
    assert np.max(np.abs(balance_blocks(M, pl.st9) - ref.M)) <= 1e-9 * np.max(np.abs(ref.M))


def test_identical_decoupled_loops_give_the_siso_worst_case_and_dk_peak():
    g, k0, lw = _loop()
    opt = MimoRobustOptions(dk=DKOptions(max_iter=1, max_order=2, gamma_rel_tol=1e-3),
                            problems=("nine",), dk_stride=1, gamma_rel_tol=1e-3)
    siso = design_robust_mimo(g, k0, 1, MimoWeights(np.eye(1), (lw,), **KW), WZ, WU, OM,
                              options=opt)
    W2 = MimoWeights(np.eye(2), (lw, lw), **KW)
    G, K = _two_loops(g, 2, 1), _two_loops(k0, 1, 1)
    mimo = design_robust_mimo(G, K, 2, W2, WZ, WU, OM, options=opt)
    s_wc, m_wc = siso.worst_case["K9_RP"], mimo.worst_case["K9_RP"]
    assert s_wc.robustly_stable and m_wc.robustly_stable
    # analysis: diag(K0_RP, K0_RP) on the MIMO set = the SISO J_WC of K0_RP
    Kd = _two_loops(siso.shaped["K9_RP"], 1, 2)
    wc_d = mimo_worst_case(mimo_youla_grid(G, K, 2, OM), W2, Kd, WZ, WU, model=G)
    np.testing.assert_allclose(wc_d.value, s_wc.value, rtol=1e-5)
    np.testing.assert_allclose(wc_d.lower, s_wc.lower, rtol=1e-5)
    # synthesis: the first K-step and its J_WC equal the SISO ones within the bisection tolerance
    g_s, g_m = siso.dk["K9_RP"].iterations[0].gamma, mimo.dk["K9_RP"].iterations[0].gamma
    np.testing.assert_allclose(g_m, g_s, rtol=2e-3)
    np.testing.assert_allclose(m_wc.value, s_wc.value, rtol=5e-3)
    # the robust design is no worse on the set than the nominal one (the max over equal loops)
    assert m_wc.value <= mimo.worst_case["K9_NP"].value
