"""NCF loop shaping (eq. 3.6, A.24) against hinfsyn on the four-block plant (eq. 3.4)."""

import math

import control
import numpy as np
import pytest

from inferctl.design.hinfsyn import hinfsyn, lft_lower
from inferctl.design.loopshaping import four_block_plant, ncf_synthesis, normalized_lcf
from inferctl.lti.norms import hinf_norm


def test_gamma_opt_equals_hankel_formula_and_hinfsyn():
    np.random.seed(1)  # noqa: NPY002 - control.rss uses the global generator
    rng = np.random.default_rng(1)
    for _ in range(12):
        G = control.rss(int(rng.integers(1, 7)), 2, 2)
        r = ncf_synthesis(G, factor=1.05)
        # eq. (3.6): gamma_opt = (1 - ||[N~ M~]||_H^2)^{-1/2}
        assert r.gamma_opt == pytest.approx((1 - r.hankel_nm**2) ** -0.5, rel=1e-8)
        # independent: bisection on the four-block plant (3.4) with Thm A.1
        s = hinfsyn(four_block_plant(G), gamma_rel_tol=1e-7)
        assert s.gamma == pytest.approx(r.gamma_opt, rel=1e-6)
        nr = hinf_norm(lft_lower(four_block_plant(G), r.controller))
        assert nr.stable and nr.value <= r.gamma * (1 + 1e-8)


def test_normalized_lcf_is_co_inner():
    G = control.ss(control.tf([1, 3], [1, 0.4, 9])) * control.ss(control.tf([1], [1, 0]))
    NM = normalized_lcf(G).NM
    for w in (0.01, 1.0, 3.0, 100.0):
        F = NM(1j * w)
        assert np.allclose(F @ F.conj().T, np.eye(1), atol=1e-10)


def test_integrator_shaped_plant_continuous_and_discrete():
    # shaped plant with an integrator (weight W1 with an integrator, the project's standard case)
    Gs = control.ss(control.tf([1, 2], [1, 0.1, 4]) * control.tf([1], [1, 0]))
    rc = ncf_synthesis(Gs, factor=1.1)
    sc = hinfsyn(four_block_plant(Gs), gamma_rel_tol=1e-7)
    assert sc.gamma == pytest.approx(rc.gamma_opt, rel=1e-6)
    Gd = control.c2d(Gs, 1e-3)
    rd = ncf_synthesis(Gd, factor=1.1)
    sd = hinfsyn(four_block_plant(Gd), gamma_rel_tol=1e-7)
    assert sd.gamma == pytest.approx(rd.gamma_opt, rel=1e-6)
    nr = hinf_norm(lft_lower(four_block_plant(Gd), rd.controller))
    assert nr.stable and nr.value <= rd.gamma * (1 + 1e-8)
    assert rd.controller.dt == pytest.approx(1e-3)
    assert math.isfinite(rd.hankel_nm)
