"""Discrete decisions and figures of the numerics on fixed inputs, printed as JSON.

Run by ``tests/test_kernels.py`` under several OpenBLAS kernels (``OPENBLAS_CORETYPE``) and
thread counts: the same inputs must give the same decisions and the figures within the
tolerance each one states (issue 16, "same records in, same answers out").
"""

from __future__ import annotations

import json
import sys

import control
import numpy as np

from inferctl.design import problems as pr
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.tracking import TrackingSpec, dc_ratio
from inferctl.design.weights import Weights
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.mu import mu_bounds

TWO_PI = 2 * np.pi


def _plant() -> control.StateSpace:
    w, zeta = TWO_PI * 5, 0.05
    gz = control.tf([1.0], [1 / w**2, 2 * zeta / w, 1.0])
    gy = 0.8 * gz * control.tf([1 / (TWO_PI * 60), 1.0], [1 / (TWO_PI * 90), 1.0])
    G = control.ss(control.tf([[gz.num[0][0]], [gy.num[0][0]]], [[gz.den[0][0]], [gy.den[0][0]]]))
    return control.sample_system(G, 1e-3, method="zoh")


def main() -> None:
    out: dict[str, object] = {}
    G = _plant()
    for crit, spec in (("thesis", None), ("tracking", TrackingSpec(corner_hz=0.5, dc_gain=100.0,
                                                                    kappa=dc_ratio(G)))):
        wts = Weights(tr_fb_hz=2.0, tracking=spec).for_plant(G[1, 0], 1.0)
        res = hinfsyn(pr.nine_block_plant(G, wts), gamma_rel_tol=1e-4)
        out[f"gamma_{crit}"] = float(res.gamma)
        out[f"verdicts_{crit}"] = [bool(f) for _g, f, _r in res.iterations]
        out[f"levels_{crit}"] = [float(g) for g, _f, _r in res.iterations]
    rng = np.random.default_rng(7)
    M = rng.standard_normal((20, 5, 5)) + 1j * rng.standard_normal((20, 5, 5))
    st = BlockStructure((full_block(1), full_block(1), full_block(3)))
    mb = mu_bounds(M, st)
    out["mu_upper"] = [float(x) for x in np.asarray(mb.upper.value)]
    out["mu_lower"] = [float(x) for x in np.asarray(mb.lower.value)]
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
