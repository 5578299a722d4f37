"""h2syn against python-control's h2syn test (Octave/SB10HD values), closed forms and slycot SB10HD."""

import math

import control
import numpy as np
import pytest

from inferctl.design.h2syn import h2syn
from inferctl.errors import AssumptionError, DataError
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.lft import lft_lower
from inferctl.lti.norms import h2_norm


def test_python_control_reference_plant():
    # python-control/python-control, control/tests/robust_test.py::TestH2::testH2syn (values from
    # Octave's h2syn, SLICOT SB10HD): K = (A, B, C, D) = (-3, 1, -1, 0).  Closed form: with the
    # cross terms C1^T D12 = 1 and B1 D21^T = 1 both AREs have X = Y = 0, F = -1, L = -1, and the
    # closed loop is identically zero (H2 norm 0).
    P = GeneralizedPlant(control.ss(-1, [[1, 1]], [[1], [1]], [[0, 1], [1, 0]]), n_u=1, n_y=1)
    r = h2syn(P)
    K = r.controller
    assert np.allclose([K.A[0, 0], K.B[0, 0], K.C[0, 0], K.D[0, 0]], [-3, 1, -1, 0], atol=1e-12)
    assert r.gamma == pytest.approx(0.0, abs=1e-12)
    assert r.closed_loop_norm == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("a", [-2.0, 0.5, 1.0, 3.0])
def test_scalar_lqg_closed_form(a):
    # x' = a x + w1 + u, z = [x; u], y = x + w2: both AREs are 2 a X - X^2 + 1 = 0, so
    # X = Y = a + sqrt(a^2 + 1), F = L = -X, and ||T||_2^2 = trace(B1' X B1) + F Y F' = X + X^3
    P = GeneralizedPlant(control.ss([[a]], [[1, 0, 1]], [[1], [0], [1]],
                                    [[0, 0, 0], [0, 0, 1], [0, 1, 0]]), n_u=1, n_y=1)
    r = h2syn(P)
    X = a + math.sqrt(a * a + 1)
    assert r.X[0, 0] == pytest.approx(X, rel=1e-12)
    assert r.Y[0, 0] == pytest.approx(X, rel=1e-12)
    assert r.gamma == pytest.approx(math.sqrt(X + X**3), rel=1e-12)
    assert r.closed_loop_norm == pytest.approx(r.gamma, rel=1e-9)
    assert np.all(r.closed_loop_poles.real < 0)


def _random_plant(rng, d22=False):
    n, m1, m2, p1, p2 = 5, 3, 1, 2, 1
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m1 + m2))
    C = rng.standard_normal((p1 + p2, n))
    D = rng.standard_normal((p1 + p2, m1 + m2))
    D[:p1, :m1] = 0.0
    if not d22:
        D[p1:, m1:] = 0.0
    return control.ss(A, B, C, D), m2, p2


@pytest.mark.oracle
def test_against_python_control_h2syn_slycot():
    pytest.importorskip("slycot")
    rng = np.random.default_rng(3)
    for _ in range(20):
        sys, m2, p2 = _random_plant(rng)
        r = h2syn(GeneralizedPlant(sys, n_u=m2, n_y=p2))
        Kp = control.h2syn(sys, p2, m2)  # SLICOT SB10HD
        w = np.array([0.1, 1.0, 10.0])
        assert np.allclose(r.controller(1j * w), Kp(1j * w), rtol=1e-7, atol=0)
        assert r.closed_loop_norm == pytest.approx(r.gamma, rel=1e-8)


def test_d22_loop_shift_keeps_the_optimum():
    # D22 is removed by the loop shift K = K0 (I + D22 K0)^{-1}: the closed loop, hence the
    # optimal H2 norm, is that of the plant with D22 = 0
    rng = np.random.default_rng(4)
    sys, m2, p2 = _random_plant(rng, d22=True)
    r = h2syn(GeneralizedPlant(sys, n_u=m2, n_y=p2))
    D0 = np.asarray(sys.D).copy()
    D0[-p2:, -m2:] = 0.0
    r0 = h2syn(GeneralizedPlant(control.ss(sys.A, sys.B, sys.C, D0), n_u=m2, n_y=p2))
    assert r.gamma == pytest.approx(r0.gamma, rel=1e-10)
    assert r.closed_loop_norm == pytest.approx(r0.gamma, rel=1e-8)
    # the closed loop recomputed with the package's LFT (independent of h2syn's own algebra)
    cl = lft_lower(GeneralizedPlant(sys, n_u=m2, n_y=p2), r.controller)
    assert h2_norm(cl) == pytest.approx(r.gamma, rel=1e-8)


def test_assumptions_are_named():
    base = np.array([[0, 0, 0], [0, 0, 1], [0, 1, 0]], dtype=float)

    def plant(A=1.0, B=((1, 0, 1),), C=((1,), (0,), (1,)), D=base):
        return GeneralizedPlant(control.ss([[A]], np.array(B).reshape(1, 3), np.array(C).reshape(3, 1),
                                           D), n_u=1, n_y=1)

    D11 = base.copy()
    D11[0, 0] = 1.0
    cases = [
        (plant(D=D11), "D11 = 0"),
        (plant(D=np.array([[0, 0, 0], [0, 0, 0], [0, 1, 0]], dtype=float)), "rank D12"),
        (plant(D=np.array([[0, 0, 0], [0, 0, 1], [0, 0, 0]], dtype=float)), "rank D21"),
        (plant(B=((1, 0, 0),)), "stabilizable"),
        (plant(C=((1,), (0,), (0,))), "detectable"),
    ]
    for P, cond in cases:
        with pytest.raises(AssumptionError) as ei:
            h2syn(P)
        assert ei.value.condition == cond
    # an undamped plant mode seen by z only through P12's zero: z = x' ... imaginary-axis zero
    Pz = GeneralizedPlant(control.ss([[0.0, 1.0], [-1.0, 0.0]], [[1, 0, 0], [0, 0, 1]],
                                     [[0, 0], [0, 0], [1, 0]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]]),
                          n_u=1, n_y=1)
    with pytest.raises(AssumptionError) as ei:
        h2syn(Pz)
    assert ei.value.condition == "imaginary-axis zeros P12"


def test_discrete_plant_is_refused():
    P = GeneralizedPlant(control.ss([[0.5]], [[1, 1]], [[1], [1]], [[0, 1], [1, 0]], 0.1), n_u=1, n_y=1)
    with pytest.raises(DataError):
        h2syn(P)
