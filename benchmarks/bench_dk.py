"""Benchmark: D-K iteration, ours vs dkpy, on Skogestad & Postlethwaite's distillation problem.

Problem (both can state it): S&P (2005) Sec. 8.12.4, Table 8.2 -- distillation column with
diagonal input uncertainty and a 2x2 performance block (``tests/robust/sp_distillation.py``);
grid ``logspace(-3, 3, 61)`` rad/min as in dkpy's example; reference peak mu 1.019.

* ours: :func:`inferctl.robust.dk.dk_iteration`, D-scale orders chosen automatically (<= 4),
  four K-steps (three D-K iterations after the first design) and with the default bounds;
* dkpy 0.1.9 (MIT; ``DkIterFixedOrder``, ``HinfSynSlicot``, ``SsvLmiBisection`` (cvxpy),
  ``DScaleFitSlicot``): three iterations with fixed 4th-order D-scales, as in its example 1.

Both returned controllers are graded by the same independent measure: our mu upper bound of
``F_l(P, K)`` on a fine grid (400 points), which the cvxpy LMI oracle matches to 1e-6.
Run: ``.venv-dev/bin/python benchmarks/bench_dk.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import logging
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "robust"))
import sp_distillation as sp

from inferctl.robust.dk import DKOptions, closed_loop_response, dk_iteration
from inferctl.robust.mu_upper import mu_upper_bound

GRID = np.logspace(-3, 3, 61)
FINE = np.logspace(-3, 3, 400)


def grade(P: object, st: object, K: object) -> float:
    """Peak mu upper bound of the closed loop on the fine grid."""
    return mu_upper_bound(closed_loop_response(P, K, FINE), st).peak  # type: ignore[arg-type]


def main() -> None:
    P, st = sp.plant()
    rows = []
    for label, opt in (("ours, 4 K-steps", DKOptions(omega_rad_s=tuple(GRID), max_iter=4)),
                       ("ours, default bounds", DKOptions(omega_rad_s=tuple(GRID)))):
        t0 = time.perf_counter()
        K, mu, info = dk_iteration(P, st, opt)
        t = time.perf_counter() - t0
        rows.append((label, t, mu, grade(P, st, K), int(K.nstates), info.stop_reason))
    try:
        import dkpy  # noqa: PLC0415 -- optional dependency
    except ImportError:
        dkpy = None
    if dkpy is not None:
        logging.disable(logging.WARNING)
        dk = dkpy.DkIterFixedOrder(controller_synthesis=dkpy.HinfSynSlicot(),
                                   structured_singular_value=dkpy.SsvLmiBisection(),
                                   d_scale_fit=dkpy.DScaleFitSlicot(), n_iterations=3, fit_order=4)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            Kd, _, mu_d, _, _ = dk.synthesize(P.sys, 2, 2, GRID, np.array([[1, 1], [1, 1], [2, 2]]))
        t = time.perf_counter() - t0
        rows.append(("dkpy 0.1.9, 3 iterations, order 4", t, float(mu_d), grade(P, st, Kd),
                     int(Kd.nstates), "fixed iterations"))
    t_ref = rows[-1][1] if dkpy is not None else rows[0][1]
    print("# D-K iteration, S&P distillation (Table 8.2: peak mu 1.019)\n")
    print("| method | time (s) | speed ratio | own peak mu | peak mu, fine grid | K states | stop |")
    print("|---|---|---|---|---|---|---|")
    for label, t, mu, fine, n, why in rows:
        print(f"| {label} | {t:.2f} | {t_ref / t:.1f}x | {mu:.4f} | {fine:.4f} | {n} | {why} |")


if __name__ == "__main__":
    main()
