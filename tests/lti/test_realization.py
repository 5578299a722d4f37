"""Minimal realization: balanced, scale-invariant staircase (inferctl.lti.realization).

References: exact Kalman decompositions built by hand (known numbers of hidden modes, the
transfer function known in closed form), slycot (SLICOT TB01PD via ``control.minreal``) as an
independent oracle where available.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.realization import minimal_realization

TS = 1e-3


def _stable(rng: np.random.Generator, n: int, p: int, m: int) -> control.StateSpace:
    """Seeded random stable system with poles in [-10, -0.5] (+ complex pairs)."""
    A = rng.standard_normal((n, n))
    A = A - (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), np.zeros((p, m)))


def _fr(sys, w):
    return FrequencyResponse.from_system(sys, w).data


def _scaled(G: control.StateSpace, scales) -> control.StateSpace:
    T = np.diag(scales)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (G.A, G.B, G.C, G.D))
    return control.ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, D, G.dt)


def test_minimal_realization_removes_copies() -> None:
    rng = np.random.default_rng(3)
    G = _stable(rng, 3, 1, 1)
    A, B, C, D = (np.asarray(x) for x in (G.A, G.B, G.C, G.D))
    T = rng.standard_normal((6, 6))
    A2 = np.block([[A, np.zeros((3, 3))], [np.zeros((3, 3)), A]])
    B2, C2 = np.vstack([B, 2 * B]), np.hstack([C, C])  # = 3 G: 3 states are redundant
    Ti = np.linalg.inv(T)
    H = control.ss(T @ A2 @ Ti, T @ B2, C2 @ Ti, 3 * D)
    Hm = minimal_realization(H)
    assert Hm.nstates == 3
    w = np.logspace(-2, 2, 30)
    assert np.max(np.abs(_fr(Hm, w) - 3 * _fr(G, w))) < 1e-9


@pytest.mark.parametrize("dt", [0.0, 0.1])
@pytest.mark.parametrize("scales", [(1e-6, 1.0, 1e6), (1e6, 1.0, 1e-6), (1.0, 1e-6, 1e6)])
def test_minimal_badly_scaled_system_keeps_its_order(dt: float, scales) -> None:
    # a minimal 3-state chain (controllable from the last state, observed at the first):
    # any diagonal state scaling is a similarity, so the order stays 3 and H(s) is unchanged
    A = np.array([[-1.0, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -3.0]])
    G = control.ss(A, [[0.0], [0.0], [1.0]], [[1.0, 0.0, 0.0]], [[0.0]])
    if dt:
        G = control.c2d(G, dt, "tustin")
    Gs = _scaled(G, scales)
    Gm = minimal_realization(Gs)
    assert Gm.nstates == 3
    w = np.linspace(0.5, 0.9 * np.pi / dt, 40) if dt else np.logspace(-2, 3, 40)
    ref = _fr(G, w)
    assert np.max(np.abs(_fr(Gm, w) - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_scaled_project_controller_keeps_three_states() -> None:
    # the thesis-style controller (lead-lag, integrator, roll-off; gains 1e4 .. 6e10 in the
    # companion form) is minimal with 3 states; two stacked copies reduce to 3 (issue 7)
    s = control.tf("s")
    wz, wp, wi, wr = (2 * np.pi * f for f in (3.67, 77.0, 2.75, 121.0))
    K = control.ss(1e4 * (s / wz + 1) / (s / wp + 1) * (s + wi) / s / (s / wr + 1))
    assert minimal_realization(K).nstates == 3
    A, B, C, D = (np.asarray(x) for x in (K.A, K.B, K.C, K.D))
    Z = np.zeros_like(B)
    H = control.ss(np.block([[A, 0 * A], [0 * A, A]]), np.block([[1.25 * B, Z], [Z, B]]),
                   np.hstack([C, C]), np.hstack([1.25 * D, D]))
    Hm = minimal_realization(H)
    assert Hm.nstates == 3
    w = np.logspace(-1, 4, 50)
    ref = _fr(H, w)
    assert np.max(np.abs(_fr(Hm, w) - ref) / np.abs(ref)) < 1e-9


@pytest.mark.parametrize("scale", [1.0, 1e-6, 1e6])
def test_known_hidden_modes_removed_exactly(scale: float) -> None:
    # modes -1 (minimal), -2 (uncontrollable), -3 (unobservable), +1 (minimal): H = 1/(s+1) + 1/(s-1)
    A = np.diag([-1.0, -2.0, -3.0, 1.0])
    H = control.ss(A, [[1.0], [0.0], [1.0], [1.0]], [[1.0, 1.0, 0.0, 1.0]], [[0.0]])
    Hs = _scaled(H, (scale, 1.0 / scale, scale, 1.0))
    Hm = minimal_realization(Hs)
    assert Hm.nstates == 2
    assert np.sort(np.linalg.eigvals(np.asarray(Hm.A)).real) == pytest.approx([-1.0, 1.0], abs=1e-9)


def test_order_against_slycot_minreal() -> None:
    pytest.importorskip("slycot")
    rng = np.random.default_rng(5)
    for _ in range(20):
        G1, G2 = _stable(rng, int(rng.integers(1, 4)), 1, 1), _stable(rng, int(rng.integers(1, 4)), 1, 1)
        n1, n2 = G1.nstates, G2.nstates
        A1, B1, C1, _ = (np.asarray(x) for x in (G1.A, G1.B, G1.C, G1.D))
        A2, _, C2, _ = (np.asarray(x) for x in (G2.A, G2.B, G2.C, G2.D))
        # G2's states are unreachable: they must go, G1's stay
        H = control.ss(np.block([[A1, np.zeros((n1, n2))], [np.zeros((n2, n1)), A2]]),
                       np.vstack([B1, np.zeros((n2, 1))]), np.hstack([C1, C2]), [[0.0]])
        ref = control.minreal(H, verbose=False)
        got = minimal_realization(H)
        assert got.nstates == ref.nstates == n1
        w = np.logspace(-2, 2, 20)
        assert np.max(np.abs(_fr(got, w) - _fr(ref, w))) < 1e-9 * max(1.0, np.max(np.abs(_fr(ref, w))))
