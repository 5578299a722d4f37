"""The level-set engine behind hinf_norm/linf_norm on hard cases, against closed forms and AB13DD."""

import math
from pathlib import Path

import control
import numpy as np
import pytest

from inferctl.lti._peak import prepare, sigma_exact
from inferctl.lti.norms import hinf_norm


def _ab13dd(sys):
    slycot = pytest.importorskip("slycot")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    p, m = D.shape
    dico = "D" if sys.isdtime(strict=True) else "C"
    return slycot.ab13dd(dico, "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, tol=1e-12)[0]


def _modal(n_modes, seed, zeta=(1e-4, 1e-2)):
    rng = np.random.default_rng(seed)
    wn = np.sort(rng.uniform(1.0, 1000.0, n_modes))
    z = rng.uniform(*zeta, n_modes)
    A = np.zeros((2 * n_modes, 2 * n_modes))
    for k in range(n_modes):
        A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = [[0.0, 1.0], [-wn[k] ** 2, -2.0 * z[k] * wn[k]]]
    return control.ss(A, rng.standard_normal((2 * n_modes, 2)), rng.standard_normal((2, 2 * n_modes)),
                      np.zeros((2, 2)))


@pytest.mark.oracle
@pytest.mark.parametrize("discrete", [False, True])
def test_benchmark_systems_against_ab13dd(discrete):
    # the systems of benchmarks/bench_norms.py: 100-state random and lightly damped modal
    np.random.seed(1)  # noqa: NPY002 - control.rss draws from numpy's global generator
    cases = [(control.rss(100, 2, 2), 0.01), (_modal(50, 0), 1e-4)]
    for G, ts in cases:
        H = control.c2d(G, ts) if discrete else G
        r = hinf_norm(H)
        assert r.value == pytest.approx(_ab13dd(H), rel=1e-10)
        assert r.iterations >= 1


def test_peak_at_infinite_frequency():
    # (2 s + 1)/(s + 1): |G| rises from 1 at DC to 2 at infinity
    r = hinf_norm(control.tf([2, 1], [1, 1]))
    assert r.value == pytest.approx(2.0, rel=1e-12)
    assert math.isinf(r.peak_omega_rad_s)
    # discrete: (2 z + 1)/(z + 0.5) ... |G(-1)| = 1/0.5 = 2 at Nyquist is the sup
    rd = hinf_norm(control.tf([2, 1], [1, 0.5], 0.1))
    assert rd.value == pytest.approx(max(3 / 1.5, 1 / 0.5), rel=1e-12)


def test_missed_candidate_is_found_by_the_level_sets():
    # eight well separated lightly damped modes of equal peak 1/(2 zeta) except one, 3 % higher,
    # whose resonance the candidate refinement (5 best candidates) may rank low: the Hamiltonian
    # test must still find it
    blocks, zetas = [], [0.01] * 8
    zetas[6] = 0.01 / 1.03
    for k, z in enumerate(zetas):
        w = 10.0 * (k + 1)
        blocks.append(control.tf([w * w], [1, 2 * z * w, w * w]))
    G = blocks[0]
    for b in blocks[1:]:
        G = control.parallel(G, b)
    r = hinf_norm(control.ss(G))
    w_grid = np.linspace(69.0, 71.0, 200001)
    ref = np.max(np.abs(control.ss(G)(1j * w_grid)))
    assert r.value == pytest.approx(ref, rel=1e-8)
    assert r.value >= ref * (1 - 1e-12)
    assert r.peak_omega_rad_s == pytest.approx(70.0, rel=1e-3)


def test_defective_state_matrix_uses_exact_evaluation():
    # nearly defective A (eigenvector matrix condition ~1e8): the modal evaluator is refused
    A = np.array([[-1.0, 1e4], [0.0, -1.0 - 1e-4]])
    G = control.ss(A, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    assert prepare(*(np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))).residues is None
    # transfer function 1e4 / ((s + 1)(s + 1 + 1e-4)): peak at DC, 1e4 / (1 + 1e-4)
    assert hinf_norm(G).value == pytest.approx(1e4 / (1 + 1e-4), rel=1e-10)


def test_exact_evaluation_is_refined_in_extended_precision():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    # stiff system with cancellation: G = 1e8/(s + 1e8) - 1e8/(s + 1e8 + 1) + 1/(s + 1)
    A = np.diag([-1e8, -1e8 - 1.0, -1.0])
    B = np.array([[1e4], [1e4], [1.0]])
    C = np.array([[1e4, -1e4, 1.0]])
    mod = prepare(A, B, C, np.zeros((1, 1)))
    w = 0.7
    s = mpmath.mpc(0, w)
    big = mpmath.mpf(10) ** 8
    ref = abs(big / (s + big) - big / (s + big + 1) + 1 / (s + 1))
    assert float(sigma_exact(mod, np.array([w]))[0]) == pytest.approx(float(ref), rel=1e-12)


def test_stiff_closed_loop_narrow_peak_regression():
    # closed loop F_l(P9, K4_NP) of the default pipeline run on the FEM model (J9 criterion,
    # 28 states, poles from -3.3e6 to -11 +- 1132j): a narrow peak at 176.02 rad/s that a
    # square-reduced Hamiltonian misplaced by 7 rad/s (||H|| ~ 4e7), so that version returned
    # 17.1087 instead of 17.1138.  Reference: mpmath (40 digits) at the returned peak frequency,
    # 17.113807541134122; a dense exact grid must not exceed the result.
    d = np.load(Path(__file__).parent / "data" / "fem_k4_j9_closed_loop.npz")
    G = control.ss(d["A"], d["B"], d["C"], d["D"])
    r = hinf_norm(G)
    assert r.value == pytest.approx(17.113807541134122, rel=1e-10)
    assert r.peak_omega_rad_s == pytest.approx(176.0196, rel=1e-5)
    mod = prepare(d["A"], d["B"], d["C"], d["D"])
    grid = sigma_exact(mod, np.linspace(170.0, 182.0, 6001))
    assert np.max(grid) <= r.value * (1 + 1e-12)


def test_dk_scaled_loop_with_a_nearly_cancelled_pole_regression():
    # D-scaled closed loop of the default run's K9_RP D-K (188 states, ||A||_1 = 1e11 raw,
    # 5e5 balanced; a pole at -2.7e-7 rad/s nearly cancelled by a zero).  The Schur search
    # evaluator is off by 20x at DC there (a guide only); the reported value must not be.
    # References: sigma_max(G(0)) = 7.431573220068075 from mpmath (40 digits, LU of A);
    # the peak 13.723756135053865 at 1286.03 rad/s from the previous engine (batched LU of the
    # raw matrices, refined in long double), an independent route through the exact values.
    d = np.load(Path(__file__).parent / "data" / "dk_scaled_loop_cancellation.npz")
    mod = prepare(d["A"], d["B"], d["C"], d["D"])
    assert float(sigma_exact(mod, np.array([0.0]))[0]) == pytest.approx(7.431573220068075, rel=1e-10)
    r = hinf_norm(control.ss(d["A"], d["B"], d["C"], d["D"]))
    assert r.value == pytest.approx(13.723756135053865, rel=1e-9)
    assert r.peak_omega_rad_s == pytest.approx(1286.0345, rel=1e-5)
