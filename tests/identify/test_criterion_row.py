"""The controller row of the control-relevant criterion for a two-degree-of-freedom controller.

References (closed forms):
- the nine-block closed loop ``[Gz; Gy; 1] S [K1, K2, 1]`` with ``V = diag(beta1, 1, 1)`` has the
  row ``H = [beta1 K1s, K2s, 1]``; for ``K1 = K2`` it is the one-degree-of-freedom row
  ``[beta1 Ks, Ks, 1]`` of Sec. 4.3, matrix for matrix;
- the co-inner factorization ``H = De^{-1} Ne`` with ``Ne Ne^* = 1`` on the unit circle gives
  ``|De| = 1 / ||H||_2`` per frequency, i.e. ``|De|^2 (beta1^2 |K1s|^2 + |K2s|^2 + 1) = 1``
  (the factorization's Riccati solution is accurate to ~1e-12 for these low-order controllers;
  1e-9 is allowed).
"""

import control
import numpy as np
import pytest

from inferctl.design.loop_controller import loop_controller
from inferctl.design.problems import shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.identify import criterion_row
from inferctl.identify.control_relevant import controller_row, two_dof_row
from inferctl.lti.coprime import coinner_lcf

TS = 1e-3
W = Weights(w1=control.tf([1.0, 20.0], [1.0, 2.0]), alpha=2.0, beta1=0.7)


def _two_dof(seed: int) -> control.StateSpace:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((4, 4))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    return control.ss(A, rng.standard_normal((4, 2)), rng.standard_normal((1, 4)),
                      rng.standard_normal((1, 2)), TS)


def test_equal_parts_give_the_one_degree_of_freedom_row() -> None:
    K = _two_dof(1)
    Kss = control.ss(K.A, np.hstack([K.B[:, [1]], K.B[:, [1]]]), K.C,
                     np.hstack([K.D[:, [1]], K.D[:, [1]]]), TS)  # K1 = K2
    H2 = criterion_row(loop_controller(Kss, label="K1 = K2"), W)
    H1 = controller_row(control.ss(shaped_controller(loop_controller(Kss, label="x").K_discrete, W)),
                        W.beta1)
    z = np.exp(1j * 2 * np.pi * np.array([0.5, 3.0, 40.0, 300.0]) * TS)
    np.testing.assert_allclose(np.array([np.asarray(H2(x)) for x in z]),
                               np.array([np.asarray(H1(x)) for x in z]), rtol=1e-10)


@pytest.mark.parametrize("seed", [2, 3])
def test_the_coinner_factor_of_the_two_dof_row_normalizes_it(seed: int) -> None:
    K = _two_dof(seed)
    H = criterion_row(loop_controller(K, label="2dof"), W)
    K12s = control.ss(shaped_controller(K, W))
    f = np.array([0.3, 2.0, 15.0, 120.0, 450.0])
    z = np.exp(1j * 2 * np.pi * f * TS)
    k1, k2 = (np.array([complex(np.asarray(K12s(x))[0, j]) for x in z]) for j in (0, 1))
    De = coinner_lcf(H).response(2 * np.pi * f).M.data[:, 0, 0]
    np.testing.assert_allclose(np.abs(De) ** 2 * (W.beta1 ** 2 * np.abs(k1) ** 2
                                                  + np.abs(k2) ** 2 + 1.0), 1.0, rtol=1e-9)


def test_a_one_input_controller_is_refused_by_the_two_dof_row() -> None:
    with pytest.raises(DataError, match="1x2"):
        two_dof_row(control.ss(_two_dof(4)[0, 1]), 0.7)
