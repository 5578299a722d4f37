"""mixed_sensitivity_plant against python-control's augw (oracle) and closed forms.

References: python-control ``augw`` (needs slycot for its interconnection; skipped without it);
the closed loop ``F_l(P, K) = [W1 S; W2 K S; W3 T]`` computed pointwise from its definition
(``S = (I + G K)^{-1}``, ``T = G K S``), thesis/Skogestad-Postlethwaite Sec. 3.8.
"""

import control
import numpy as np
import pytest

from inferctl.design.mixed_sensitivity import mixed_sensitivity_plant
from inferctl.errors import ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.lft import lft_lower

W = np.logspace(-2, 3, 60)


def _fr(sys):
    return FrequencyResponse.from_system(sys, W).data


def _siso_case():
    s = control.tf("s")
    G = 200 / (10 * s + 1) / (0.05 * s + 1) ** 2  # Skogestad-Postlethwaite Example 2.11
    W1 = (s / 1.5 + 10) / (s + 10 * 1e-4)
    W2 = control.tf([0.5, 1.0], [0.01, 1.0])
    W3 = control.tf([1.0, 2.0], [1.0, 40.0])
    return G, W1, W2, W3


def test_closed_loop_is_weighted_s_ks_t():
    G, W1, W2, W3 = _siso_case()
    P = mixed_sensitivity_plant(G, W1, W2, W3)
    assert P.z_groups == (("z1", 1), ("z2", 1), ("z3", 1))
    K = control.tf([2.0, 1.0], [1.0, 0.0])  # a PI controller
    cl = lft_lower(P, control.ss(K))
    g, k = _fr(G)[:, 0, 0], _fr(K)[:, 0, 0]
    S = 1 / (1 + g * k)
    ref = np.stack([_fr(W1)[:, 0, 0] * S, _fr(W2)[:, 0, 0] * k * S, _fr(W3)[:, 0, 0] * g * k * S], 1)
    np.testing.assert_allclose(_fr(cl)[:, :, 0], ref, rtol=1e-9, atol=1e-12)


@pytest.mark.oracle
@pytest.mark.parametrize("which", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (1, 1, 0)])
def test_equals_augw_siso(which):
    pytest.importorskip("slycot")
    G, W1, W2, W3 = _siso_case()
    ws = [w if on else None for w, on in zip((W1, W2, W3), which, strict=True)]
    ours = mixed_sensitivity_plant(G, *ws)
    ref = control.augw(control.ss(G), *[None if w is None else control.ss(w) for w in ws])
    np.testing.assert_allclose(_fr(ours.sys), _fr(ref), rtol=1e-9, atol=1e-12)


@pytest.mark.oracle
def test_equals_augw_mimo():
    pytest.importorskip("slycot")
    G = control.ss([[-1.0, -2], [-3, -4]], np.eye(2), np.eye(2), np.eye(2))
    W1 = control.ss([-2.0], [2.0], [1.0], [2.0])
    W2 = control.ss(control.tf([1.0, 3.0], [1.0, 30.0]))
    ours = mixed_sensitivity_plant(G, W1, W2)
    ref = control.augw(G, W1, W2)
    np.testing.assert_allclose(_fr(ours.sys), _fr(ref), rtol=1e-9, atol=1e-12)


def test_bad_input_raises():
    G, _, _, _ = _siso_case()
    with pytest.raises(ShapeError, match="at least one"):
        mixed_sensitivity_plant(G)
    with pytest.raises(ShapeError, match="SISO or 1x1"):
        mixed_sensitivity_plant(G, W1=np.eye(2))
