"""Reference values from peers' test suites and examples, each recomputed with inferctl.

Every row names the repository and file the value comes from, the value and the tolerance used
there (or a tighter one where the peer value has more digits).  Sources:

- ``PC-norm``: python-control/python-control, control/tests/sysnorm_test.py (values "computed in
  MATLAB"; discrete systems are ``sample_system(G, 0.1)``, zero-order hold);
- ``PC-robust``: python-control/python-control, control/tests/robust_test.py (Octave/SLICOT values
  for h2syn; Skogestad & Postlethwaite Example 2.11 for mixsyn);
- ``harold``: ilayn/harold, harold/tests/test_system_props.py;
- ``SLICOT``: the AB13DD documentation example (SLICOT library, http://slicot.org, routine AB13DD);
- ``ROC-gmf``: JuliaControl/RobustAndOptimalControl.jl, test/test_glover_mcfarlane.jl;
- ``ROC-hinf``: JuliaControl/RobustAndOptimalControl.jl, test/test_hinf_design.jl with
  examples/hinf_example_MIT.jl;
- ``ROC-h2``: JuliaControl/RobustAndOptimalControl.jl, test/test_h2_design.jl.

The rows in ``HINFSYN_BROKEN`` failed before the two ``hinfsyn`` fixes of issue 7 (early stop of the
bisection, non-monotone feasibility test); they are regression cases now.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
import pytest

from inferctl.design.h2syn import h2syn
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.loopshaping import ncf_gamma_opt
from inferctl.design.ncf_margin import ncf_margin
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import h2_norm, hinf_norm, linf_norm


@dataclass(frozen=True)
class Ref:
    """One reference value: what is computed, the expected value and its tolerance."""

    name: str
    source: str
    compute: Callable[[], float]
    expected: float
    rel: float | None = None
    abs: float | None = None


def _tf(num, den, dt=0):
    return control.tf(num, den, dt)


s = control.tf("s")
G1 = 1 / (s + 1)
G2 = 1 / (1 - s)
G3 = 1 / (s**2 + 1)
G4 = control.ss(
    [[-1.017041847539126, -0.224182952826418, 0.042538079149249],
     [-0.310374015319095, -0.516461581407780, -0.119195790221750],
     [-1.452723568727942, 1.7995860837102088, -1.491935830615152]],
    [[0.312858596637428, -0.164879019209038], [-0.864879917324456, 0.627707287528727],
     [-0.030051296196269, 1.093265669039484]],
    [[1.109273297614398, 0.077359091130425, -1.113500741486764],
     [-0.863652821988714, -1.214117043615409, -0.006849328103348]],
    np.zeros((2, 2)))


def zoh(G):
    return control.sample_system(G, 0.1)


# SLICOT AB13DD documentation example: three lightly damped modes, B = C^T = [1 0 1 0 1 0]
AB13DD_EXAMPLE = control.ss(
    [[0, 1, 0, 0, 0, 0], [-0.5, -0.0002, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, -1, -0.00002, 0, 0],
     [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, -2, -0.000002]],
    [[1], [0], [1], [0], [1], [0]], [[1, 0, 1, 0, 1, 0]], [[0]])

# controller K0 printed in test_glover_mcfarlane.jl (K = -K0 for negative feedback)
K0 = control.ss(
    [[0.0, -0.7189, 0.0453, -2.9175], [0.0, -2.0493, -2.5616, 2.0], [0.0, 3.601, -0.4988, 0.0],
     [0.0, -1.2189, -0.5797, -2.9175]],
    [[0.0], [0.0985], [0.7981], [1.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])

# Skogestad & Postlethwaite Example 2.11 plant, also the MIT 16.323 example plant
G_SP = control.ss(control.tf([200], [10, 1]) * control.tf([1], [0.05, 1]) ** 2)


def s_ks_plant(G, WS, wu):
    """``P = [[WS, -WS G], [0, wu], [I, -G]]`` (S/KS mixed sensitivity, SISO, ``u = K e``)."""
    Ag, Bg, Cg, Dg = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (G.A, G.B, G.C, G.D))
    W = control.ss(WS)
    Aw, Bw, Cw, Dw = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (W.A, W.B, W.C, W.D))
    ng, nw = Ag.shape[0], Aw.shape[0]
    A = np.block([[Ag, np.zeros((ng, nw))], [-Bw @ Cg, Aw]])
    B = np.block([[np.zeros((ng, 1)), Bg], [Bw, -Bw @ Dg]])
    C = np.block([[-Dw @ Cg, Cw], [np.zeros((1, ng + nw))], [-Cg, np.zeros((1, nw))]])
    D = np.block([[Dw, -Dw @ Dg], [np.zeros((1, 1)), np.array([[wu]])], [np.ones((1, 1)), -Dg]])
    return GeneralizedPlant(control.ss(A, B, C, D), n_u=1, n_y=1)


def sp_weight(M=1.5, wb=10.0, A=1e-4):
    return control.tf([1 / M, wb], [1, wb * A])


def zdg_h2_example():
    """Plant of test_h2_design.jl ("example 19.1"): A, B1, B2, C1, C2, D12 = [0; 1], D21 = [0 1]."""
    A = np.array([[-1.0, 0, 4], [0, 2, 0], [0, 0, -3]])
    B1 = np.array([[0.0, 0], [1, 0], [0, 0]])
    B2 = np.ones((3, 1))
    C1, C2 = B1.T, B2.T
    D12 = np.array([[0.0], [1.0]])
    return GeneralizedPlant.from_blocks(A, B1, B2, C1, C2, np.zeros((2, 2)), D12, D12.T, np.zeros((1, 1)))


K_ML = control.ss(
    [[-1.0, -4.236148004700622, 4.0], [-4.23607198996497, -6.472215758593602, -4.23607198996497],
     [0.0, -4.236148004700622, -3.0]],
    [[0.0], [4.23607198996497], [0.0]], [[0.0, -4.236148004700622, 0.0]], [[0.0]])


def _h2_controller_mismatch():
    K = h2syn(zdg_h2_example()).controller
    w = np.array([0.1, 1.0, 10.0])
    return float(np.max(np.abs(K(1j * w) - K_ML(1j * w)) / np.abs(K_ML(1j * w))))


NORMS = [
    Ref("G1 hinf", "PC-norm", lambda: hinf_norm(G1).value, 1.0, rel=1e-9),
    Ref("G1 h2", "PC-norm", lambda: h2_norm(G1), 0.707106781186547, rel=1e-12),
    Ref("Gd1 hinf", "PC-norm", lambda: hinf_norm(zoh(G1)).value, 1.0, rel=1e-9),
    # the MATLAB value differs from the closed form sqrt((1 - a)/(1 + a)), a = exp(-0.1), by 1.1e-8
    # relative (the peer asserts np.allclose, rtol 1e-5); the closed-form row below is tight
    Ref("Gd1 h2", "PC-norm", lambda: h2_norm(zoh(G1)), 0.223513699524858, rel=1e-7),
    Ref("Gd1 h2 (closed form of the same system)", "PC-norm", lambda: h2_norm(zoh(G1)),
        math.sqrt((1 - math.exp(-0.1)) / (1 + math.exp(-0.1))), rel=1e-13),
    Ref("G2 (unstable) linf", "PC-norm", lambda: linf_norm(G2).value, 1.0, rel=1e-9),
    Ref("G2 (unstable) h2", "PC-norm", lambda: h2_norm(G2), math.inf),
    Ref("Gd2 (unstable) linf", "PC-norm", lambda: linf_norm(zoh(G2)).value, 1.0, rel=1e-9),
    Ref("Gd2 (unstable) h2", "PC-norm", lambda: h2_norm(zoh(G2)), math.inf),
    Ref("G3 (poles on axis) linf", "PC-norm", lambda: linf_norm(G3).value, math.inf),
    Ref("G3 (poles on axis) h2", "PC-norm", lambda: h2_norm(G3), math.inf),
    Ref("Gd3 (poles on circle) linf", "PC-norm", lambda: linf_norm(zoh(G3)).value, math.inf),
    Ref("Gd3 (poles on circle) h2", "PC-norm", lambda: h2_norm(zoh(G3)), math.inf),
    Ref("G4 MIMO hinf", "PC-norm", lambda: hinf_norm(G4).value, 4.276759162964244, rel=1e-9),
    Ref("G4 MIMO h2", "PC-norm", lambda: h2_norm(G4), 2.237461821810309, rel=1e-12),
    Ref("Gd4 MIMO hinf", "PC-norm", lambda: hinf_norm(zoh(G4)).value, 4.276759162964228, rel=1e-9),
    Ref("Gd4 MIMO h2", "PC-norm", lambda: h2_norm(zoh(G4)), 0.707434962289554, rel=1e-12),
    Ref("100/(s^2+10s+100) hinf", "harold", lambda: hinf_norm(_tf([100], [1, 10, 100])).value,
        1.1547, abs=5e-5),
    Ref("100/(s^2+10s+100) h2", "harold", lambda: h2_norm(_tf([100], [1, 10, 100])), 2.2360679,
        abs=1e-7),
    Ref("(s+2)/(s+1) [1 -3] hinf", "harold",
        lambda: hinf_norm(control.ss(_tf([1, 2], [1, 1])) * np.array([[1.0, -3.0]])).value,
        2 * math.sqrt(10), rel=1e-12),
    Ref("(s+2)/(s+1) [1 -3] h2", "harold",
        lambda: h2_norm(control.ss(_tf([1, 2], [1, 1])) * np.array([[1.0, -3.0]])), math.inf),
    Ref("AB13DD example linf", "SLICOT", lambda: linf_norm(AB13DD_EXAMPLE).value, 5.0e5, rel=1e-2),
    Ref("AB13DD example peak", "SLICOT", lambda: linf_norm(AB13DD_EXAMPLE).peak_omega_rad_s, 1.414,
        rel=1e-2),
]

MARGINS = [
    Ref("ncfmargin 4/(s-0.001), K=1", "ROC-gmf",
        lambda: ncf_margin(_tf([4], [1, -0.001]), _tf([1], [1])).margin, 0.7069, abs=1e-3),
    Ref("ncfmargin (s+5)/(s^2+2s+10), K=-K0", "ROC-gmf",
        lambda: ncf_margin(_tf([1, 5], [1, 2, 10]), -K0).margin, 0.4472, abs=1e-3),
    Ref("glover_mcfarlane gamma_min, W1 = (s+2)/(s+1e-6)", "ROC-gmf",
        lambda: ncf_gamma_opt(control.ss(G_SP * control.tf([1, 2], [1, 1e-6]))), 2.34, abs=5e-3),
]

SYNTHESIS = [
    Ref("h2syn x'=-x+w+u: K(0) = -1/3", "PC-robust",
        lambda: float(np.real(h2syn(GeneralizedPlant(control.ss(-1, [[1, 1]], [[1], [1]],
                                                                [[0, 1], [1, 0]]), 1, 1)).controller(0))),
        -1 / 3, rel=1e-12),
    Ref("h2syn example 19.1 closed-loop H2 norm", "ROC-h2", lambda: h2syn(zdg_h2_example()).gamma,
        8.9582, rel=1e-3),
    Ref("h2syn example 19.1 controller vs K_ML (rel. mismatch)", "ROC-h2", _h2_controller_mismatch,
        0.0, abs=1e-3),
]

HINFSYN_OK = [
    Ref("mixsyn S&P Ex. 2.11 (W1 = (s/1.5 + 10)/(s + 1e-3), W2 = 1) gamma", "PC-robust",
        lambda: hinfsyn(s_ks_plant(G_SP, sp_weight(), 1.0), gamma_rel_tol=1e-6).gamma, 1.37, abs=1e-2),
]

# fail on this branch: hinfsyn returns gamma = 1.0 with gamma_lower = 0.667 (the early stop of issue 7)
HINFSYN_BROKEN = [
    Ref("MIT 16.323 example (WS as S&P, WU = 0.1) gamma", "ROC-hinf",
        lambda: hinfsyn(s_ks_plant(G_SP, sp_weight(), 0.1), gamma_rel_tol=1e-6).gamma, 0.923430124918,
        abs=1e-3),
]


def _check(ref: Ref) -> None:
    got = ref.compute()
    if math.isinf(ref.expected):
        assert math.isinf(got), f"{ref.name} ({ref.source}): expected inf, got {got}"
        return
    assert got == pytest.approx(ref.expected, rel=ref.rel, abs=ref.abs), f"{ref.name} ({ref.source})"


@pytest.mark.parametrize("ref", NORMS + MARGINS + SYNTHESIS + HINFSYN_OK + HINFSYN_BROKEN,
                         ids=lambda r: f"{r.source}: {r.name}")
def test_reference_value(ref):
    _check(ref)


@pytest.mark.oracle
def test_ab13dd_example_against_slycot():
    slycot = pytest.importorskip("slycot")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (AB13DD_EXAMPLE.A, AB13DD_EXAMPLE.B,
                                                       AB13DD_EXAMPLE.C, AB13DD_EXAMPLE.D))
    ref, fpeak = slycot.ab13dd("C", "I", "N", "D", 6, 1, 1, A, np.eye(6), B, C, D, tol=1e-12)
    r = linf_norm(AB13DD_EXAMPLE)
    assert r.value == pytest.approx(ref, rel=1e-10)
    assert r.peak_omega_rad_s == pytest.approx(fpeak, rel=1e-6)
