"""``balanced_realization``: a diagonal similarity of a D-K controller (same transfer function).

Reference: the closed form of a similarity, ``C T (zI - T^-1 A T)^-1 T^-1 B + D = C (zI - A)^-1 B + D``.
"""

import control
import numpy as np

from inferctl.robust import balanced_realization


def test_balanced_realization_keeps_the_transfer_function_and_shrinks_the_matrices():
    # a similarity leaves the transfer function unchanged (closed form: C (zI - A)^-1 B + D)
    rng = np.random.default_rng(7)
    n = 12
    T = np.diag(10.0 ** rng.uniform(-5, 5, n))  # badly scaled coordinates, as out of D-K
    A0 = np.diag(rng.uniform(-0.9, 0.9, n)) + 0.05 * rng.standard_normal((n, n))
    B0, C0, D = rng.standard_normal((n, 2)), rng.standard_normal((1, n)), [[0.3, -0.1]]
    K0 = control.ss(A0, B0, C0, D, 1e-3)
    K = control.ss(np.linalg.solve(T, A0 @ T), np.linalg.solve(T, B0), C0 @ T, D, 1e-3)
    Kb = balanced_realization(K)
    z = np.exp(1j * np.linspace(0.01, 3.1, 50))
    np.testing.assert_allclose(Kb(z), K0(z), rtol=1e-9)
    big = max(np.abs(K.B).max(), np.abs(K.C).max())
    assert max(np.abs(Kb.B).max(), np.abs(Kb.C).max()) < 1e-3 * big
