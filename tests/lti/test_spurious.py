"""Spurious Nyquist-pole cleanup (issue 20 item 6), on constructed models with a known extra mode.

``G = G0 + c b^T / (z - lambda)``: the removed part and the cleaned model are known in closed
form.  References: the cleaned model's FRF equals ``G0``'s (modal truncation is exact up to the
rounding of the modal transformation, whose condition number is small here: tolerance 1e-9 of
the peak); the removed gain at Nyquist is ``||c b^T|| / (1 - |lambda|)`` (a rank-one real pole).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.spurious import remove_nyquist_poles

TS = 1e-3


def _g0(seed: int = 3) -> control.StateSpace:
    rng = np.random.default_rng(seed)
    blocks = []
    for r, th in ((0.95, 0.05), (0.9, 0.6), (0.8, 2.2), (0.7, 2.9)):
        blocks.append(r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]))
    A = np.zeros((9, 9))
    for i, b in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    A[8, 8] = 0.5
    return control.ss(A, rng.standard_normal((9, 3)), rng.standard_normal((2, 9)),
                      0.1 * rng.standard_normal((2, 3)), TS)


def _with_mode(G0: control.StateSpace, lam: complex | float, scale: float) -> control.StateSpace:
    rng = np.random.default_rng(11)
    if isinstance(lam, complex):
        Ax = np.array([[lam.real, lam.imag], [-lam.imag, lam.real]])
    else:
        Ax = np.array([[lam]])
    k = Ax.shape[0]
    b, c = rng.standard_normal((k, 3)), rng.standard_normal((2, k))
    top = max(np.linalg.norm(np.asarray(G0.C)[:, [i]] @ np.asarray(G0.B)[[i]], 2) for i in [8])
    f = np.sqrt(scale * top / np.linalg.norm(c @ b, 2))
    A = np.block([[np.asarray(G0.A), np.zeros((9, k))], [np.zeros((k, 9)), Ax]])
    return control.ss(A, np.vstack([G0.B, f * b]), np.hstack([G0.C, f * c]), G0.D, TS)


def test_removes_the_nyquist_pole_and_keeps_the_rest():
    G0 = _g0()
    lam = -0.9999987
    G = _with_mode(G0, lam, 1e-3)
    out = remove_nyquist_poles(G)
    assert len(out.removed_poles) == 1 and out.removed_poles[0] == pytest.approx(lam, abs=1e-12)
    assert out.system.nstates == 9
    w = 2 * np.pi * np.linspace(1.0, 499.0, 200)
    ref = FrequencyResponse.from_system(G0, w).data
    got = FrequencyResponse.from_system(out.system, w).data
    assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))
    # rank-one real pole: removed part c b^T / (z - lam), at z = -1: ||c b^T|| / (1 - |lam|)
    B, C = np.asarray(G.B), np.asarray(G.C)
    r = np.linalg.norm(C[:, 9:] @ B[9:], 2)
    assert out.gain_at_nyquist == pytest.approx(r / (1 - abs(lam)), rel=1e-9)
    assert out.gain_at_dc == pytest.approx(r / (1 - lam), rel=1e-9)
    assert out.removed is not None and out.removed.nstates == 1


def test_complex_pair_at_nyquist_is_removed():
    G = _with_mode(_g0(), complex(-0.9995, 2e-4), 1e-3)
    out = remove_nyquist_poles(G)
    assert len(out.removed_poles) == 2 and out.system.nstates == 9


@pytest.mark.parametrize(("lam", "scale"), [(-0.9999987, 0.5), (-0.95, 1e-4), (0.9999987, 1e-4)])
def test_keeps_modes_that_are_not_spurious(lam, scale):
    # a large residue, a pole farther than the radius, a pole near +1 (a slow physical mode)
    G = _with_mode(_g0(), lam, scale)
    out = remove_nyquist_poles(G)
    assert out.removed_poles == () and out.system is G and out.removed is None


def test_bad_input():
    with pytest.raises(ShapeError):
        remove_nyquist_poles(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    with pytest.raises(DataError):
        remove_nyquist_poles(_g0(), radius=0.0)
