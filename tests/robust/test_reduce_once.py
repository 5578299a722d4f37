"""``reduce_controller`` balances the coprime factors once and slices them per order.

Reference: :func:`inferctl.robust.reduce.coprime_balanced_truncation` itself, called afresh for
each order (it recomputes the factorization and the Gramian factors): the same operations on
the same data, so every tried controller must equal it bit for bit.  The bisection on the order
with a criterion that grows by 0.49 % per removed state and a 2 % tolerance must stop at 8 of
12.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from inferctl.robust.reduce import coprime_balanced_truncation, reduce_controller


def _controller(seed: int, n: int) -> control.StateSpace:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    rho = 1.02 if seed % 2 else 0.95  # odd seeds: an unstable controller
    A *= rho / max(abs(np.linalg.eigvals(A)))
    return control.ss(A, rng.standard_normal((n, 1)), rng.standard_normal((1, n)),
                      rng.standard_normal((1, 1)), 1e-3)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_every_tried_order_is_the_fresh_truncation(seed: int) -> None:
    K = _controller(seed, 12)
    seen: list[control.StateSpace] = []

    def j_wc(Kr: control.StateSpace) -> float:
        seen.append(Kr)
        return 1.0 + 0.0049 * (K.nstates - Kr.nstates)  # within 2 % down to 8 states

    res = reduce_controller(K, j_wc, rel_tol=0.02, full_value=1.0)
    assert seen, "no order was tried"
    for Kr in seen:
        fresh = coprime_balanced_truncation(K, int(Kr.nstates)).controller
        for name in ("A", "B", "C", "D"):
            np.testing.assert_array_equal(np.asarray(getattr(Kr, name)),
                                          np.asarray(getattr(fresh, name)))
    assert len(seen) >= 3 and res.reduced.order == 8
