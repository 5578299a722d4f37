"""NCF loop shaping (eq. 3.6, A.24) against hinfsyn on the four-block plant (eq. 3.4)."""

import math

import control
import numpy as np
import pytest

from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.loopshaping import loop_shaping_plant, ncf_synthesis
from inferctl.lti.lft import lft_lower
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
        s = hinfsyn(loop_shaping_plant(G), gamma_rel_tol=1e-7)
        assert s.gamma == pytest.approx(r.gamma_opt, rel=1e-6)
        nr = hinf_norm(lft_lower(loop_shaping_plant(G), r.controller))
        assert nr.stable and nr.value <= r.gamma * (1 + 1e-8)


def test_integrator_shaped_plant_continuous_and_discrete():
    # shaped plant with an integrator (weight W1 with an integrator, the project's standard case)
    Gs = control.ss(control.tf([1, 2], [1, 0.1, 4]) * control.tf([1], [1, 0]))
    rc = ncf_synthesis(Gs, factor=1.1)
    sc = hinfsyn(loop_shaping_plant(Gs), gamma_rel_tol=1e-7)
    assert sc.gamma == pytest.approx(rc.gamma_opt, rel=1e-6)
    Gd = control.c2d(Gs, 1e-3)
    rd = ncf_synthesis(Gd, factor=1.1)
    sd = hinfsyn(loop_shaping_plant(Gd), gamma_rel_tol=1e-7)
    assert sd.gamma == pytest.approx(rd.gamma_opt, rel=1e-6)
    nr = hinf_norm(lft_lower(loop_shaping_plant(Gd), rd.controller))
    assert nr.stable and nr.value <= rd.gamma * (1 + 1e-8)
    assert rd.controller.dt == pytest.approx(1e-3)
    assert math.isfinite(rd.hankel_nm)
