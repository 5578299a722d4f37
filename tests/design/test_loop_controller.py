"""Any discrete LTI controller in the loop of the experiments (issue 21).

References: the loop ``u = -K2 y`` of a two-degree-of-freedom ``[K1, K2]`` with ``r_z = 0``
(:func:`inferctl.design.criteria.closed_loop_rz`, ``S = 1/(1 + K2 Gy)``): the loop part is the
second column, matrix for matrix; the inverse Tustin map is exact on the unit circle
(``z = exp(j w ts)`` maps to ``s = j (2/ts) tan(w ts/2)``, Zhou, Doyle & Glover Sec. 21.3), so
the continuous equivalent must reproduce the discrete response there to rounding (1e-10 relative
for these well-conditioned low-order systems); ``K_s = W1^{-1} K`` of a controller built as
``W1 K_s`` (the construction is the oracle), to the 1e-6 of the grid check in
:func:`inferctl.design.problems.shaped_controller`.
"""

import control
import numpy as np
import pytest

from inferctl.design.loop_controller import LoopController, loop_controller
from inferctl.design.problems import _shaped_tf, shaped_controller
from inferctl.design.shaped_ss import strip_weight
from inferctl.design.weights import Weights
from inferctl.errors import DataError, ShapeError

TS = 1e-3


def _stable(n, m, seed, dt=TS):
    """A random stable discrete system (poles inside radius 0.95), n states, m inputs."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((1, n)),
                      rng.standard_normal((1, m)), dt)


def test_loop_part_of_a_2dof_controller_is_its_e_y_column():
    K = _stable(5, 2, 1)
    L = loop_controller(K, label="K9_RP of step 0")
    assert isinstance(L, LoopController) and L.ts_s == TS and L.label == "K9_RP of step 0"
    np.testing.assert_array_equal(L.K_discrete.A, K.A)
    np.testing.assert_array_equal(L.K_discrete.B, K.B[:, [1]])
    np.testing.assert_array_equal(L.K_discrete.D, K.D[:, [1]])
    # continuous equivalent by the inverse Tustin map: equal at s = j (2/ts) tan(w ts / 2)
    w = 2 * np.pi * np.geomspace(1.0, 450.0, 30)
    hd = np.array([complex(np.asarray(L.K_discrete(np.exp(1j * x * TS))).item()) for x in w])
    hc = np.array([complex(np.asarray(L.K_continuous(1j * (2 / TS) * np.tan(x * TS / 2))).item())
                   for x in w])
    np.testing.assert_allclose(hc, hd, rtol=1e-10)


def test_siso_controller_is_used_as_it_is():
    K = _stable(3, 1, 2)
    L = loop_controller(K, label="K")
    for m in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(L.K_discrete, m), getattr(K, m))


@pytest.mark.parametrize(("K", "err", "match"), [
    (control.ss(control.tf([1.0], [1.0, 1.0])), DataError, "must be discrete-time"),
    (control.ss(np.eye(1) * 0.5, np.ones((1, 3)), np.ones((1, 1)), np.zeros((1, 3)), TS),
     ShapeError, "1x1"),
    (control.ss(np.array([[-1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), TS),
     DataError, "pole at z = -1"),
])
def test_bad_controllers_are_one_line_errors(K, err, match):
    with pytest.raises(err, match=match):
        loop_controller(K, label="bad")


@pytest.mark.parametrize("m", [1, 2])
def test_high_order_controller_is_unshaped_in_state_space(m, monkeypatch):
    w = Weights().for_plant(control.tf([1.0], [1.0, 0.0, 0.0]), bandwidth_hz=60.0)
    Ks = _stable(40, m, 3 + m)
    K = control.series(Ks, w.w1_ss(TS))            # K = W1 K_s, 40 + 3 states
    om = 2 * np.pi * np.geomspace(0.1, 450.0, 60)
    want = np.asarray(Ks(np.exp(1j * om * TS))).reshape(m, -1)
    got_ss = strip_weight(K, w.w1_ss(TS))
    assert got_ss.nstates == Ks.nstates            # exactly the modes of W1 removed
    np.testing.assert_allclose(np.asarray(got_ss(np.exp(1j * om * TS))).reshape(m, -1), want,
                               rtol=1e-6)
    # shaped_controller falls back to it when the transfer-function route misses its check
    # (it does for the 67-state K9_RP of the twin run; forced here by a wrong tf result)
    monkeypatch.setattr("inferctl.design.problems._shaped_tf", lambda K, w1: 2.0 * Ks)
    got = shaped_controller(K, w)
    assert got.nstates == Ks.nstates
    np.testing.assert_allclose(np.asarray(got(np.exp(1j * om * TS))).reshape(m, -1), want,
                               rtol=1e-6)


def test_low_order_controller_keeps_the_transfer_function_route():
    w = Weights().for_plant(control.tf([1.0], [1.0, 0.0, 0.0]), bandwidth_hz=60.0)
    K = control.series(_stable(3, 1, 9), w.w1_ss(TS))
    got, ref = shaped_controller(K, w), _shaped_tf(K, w.w1_tf(TS))
    for m in ("A", "B", "C", "D"):  # bit for bit the result of before (issue 21: step 0 unchanged)
        np.testing.assert_array_equal(getattr(got, m), getattr(ref, m))


def test_continuous_controller_is_unshaped_through_the_bilinear_map():
    w = Weights().for_plant(control.tf([1.0], [1.0, 0.0, 0.0]), bandwidth_hz=60.0)
    rng = np.random.default_rng(7)
    A = rng.standard_normal((12, 12))
    A = A - (max(np.linalg.eigvals(A).real) + 50.0) * np.eye(12)   # stable
    Ks = control.ss(A, rng.standard_normal((12, 1)), rng.standard_normal((1, 12)),
                    rng.standard_normal((1, 1)))
    K = control.series(Ks, w.w1_ss(None))
    got = strip_weight(K, w.w1_ss(None))
    om = 2 * np.pi * np.geomspace(0.1, 1e3, 40)
    np.testing.assert_allclose(np.asarray(got(1j * om)).ravel(), np.asarray(Ks(1j * om)).ravel(),
                               rtol=1e-6)
