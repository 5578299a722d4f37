"""State-space helpers: Gramians/Hankel singular values, stability.

References: slycot (SLICOT AB13AD via ``control.hsvd``) as
oracle where available; closed forms otherwise.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from inferctl.errors import AssumptionError
from inferctl.lti.smith import hankel_singular_values
from inferctl.lti.ssops import system_stability

TS = 1e-3


def _stable(rng: np.random.Generator, n: int, p: int, m: int) -> control.StateSpace:
    """Seeded random stable system with poles in [-10, -0.5] (+ complex pairs)."""
    A = rng.standard_normal((n, n))
    A = A - (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), np.zeros((p, m)))


@pytest.mark.parametrize("dt", [0.0, TS])
def test_hankel_singular_values_against_slycot(dt: float) -> None:
    # discrete: Hankel singular values are invariant under the Tustin map, so the
    # continuous slycot values are the oracle for c2d(G, "tustin")
    pytest.importorskip("slycot")
    G = _stable(np.random.default_rng(11), 5, 2, 2)
    Gd = control.c2d(G, dt, "tustin") if dt else G
    assert np.allclose(hankel_singular_values(Gd), control.hsvd(G), rtol=1e-7)


def test_hankel_first_order_closed_form() -> None:
    # G = b/(s + a): P = b^2/(2a), Q = 1/(2a) -> sigma_H = |b|/(2a)
    assert hankel_singular_values(control.ss(-2.0, 3.0, 1.0, 0.0))[0] == pytest.approx(0.75)
    with pytest.raises(AssumptionError):
        hankel_singular_values(control.ss(1.0, 1.0, 1.0, 0.0))


def test_stability_measures() -> None:
    r = system_stability(control.ss(np.diag([-1.0, 0.5]), np.ones((2, 1)), np.ones((1, 2)), 0.0))
    assert not r.stable
    assert r.max_real_part == pytest.approx(0.5)
    rd = system_stability(control.ss(np.diag([0.2, -0.9]), np.ones((2, 1)), np.ones((1, 2)), 0.0, TS))
    assert rd.stable
    assert rd.spectral_radius == pytest.approx(0.9)
