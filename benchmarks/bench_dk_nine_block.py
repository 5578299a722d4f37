"""Independent check of D-K on the nine-block problem: our standard-mu D-K against dkpy.

The robust nine-block plant ``P9`` of a run (``inferctl run --out OUT --until robust`` first;
its cached upstream stages are read) with the structure ``Delta_z, Delta_u`` (1x1) and the 3x3
performance block, all *free* (standard mu, eq. (7.4)): dkpy 0.1.9 solves standard mu only,
so both solve the same problem.  ``DkIterFixedOrder`` with ``HinfSynSlicot``,
``SsvLmiBisection`` (cvxpy) and ``DScaleFitSlicot`` (order 4) against
:func:`inferctl.robust.dk_iteration` with the standard structure.  Both controllers are graded
by our mu upper bound on the same fine grid.
Run: ``.venv-dev/bin/python benchmarks/bench_dk_nine_block.py OUT``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import logging
import pickle
import sys
import time
import warnings
from pathlib import Path

import control
import numpy as np

from inferctl.pipeline.config import load_config
from inferctl.pipeline.stage import StageInputs
from inferctl.pipeline.stage_experiment import compute_weights
from inferctl.robust import DKOptions, dk_iteration, robust_set_plants
from inferctl.robust.dk import closed_loop_response
from inferctl.robust.mu_upper import mu_upper_bound


def _load(out: str, name: str) -> object:
    path = sorted(Path(out, "cache").glob(f"{name}-*.pkl"), key=os.path.getmtime)[-1]
    with path.open("rb") as fh:
        return pickle.load(fh)


def _d2c_tustin(sys: control.StateSpace) -> control.StateSpace:
    """Continuous system whose Tustin map is ``sys`` (inverse of scipy's bilinear, alpha = 1/2)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
    T = float(sys.dt)
    Ri = np.linalg.inv(A + np.eye(A.shape[0]))
    return control.ss((2 / T) * (np.eye(A.shape[0]) - 2 * Ri), 2 * Ri @ B / T, 2 * C @ Ri,
                      D - C @ Ri @ B)


def main() -> None:
    """Run both D-K iterations on P9 (standard mu) and print a table."""
    out = sys.argv[1] if len(sys.argv) > 1 else "/tmp/inferctl-out"
    n_iter = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    exp = _load(out, "experiment")
    w = compute_weights(StageInputs(load_config(), {"experiment": exp}, lambda a, b: None))
    G = _load(out, "identification").model  # type: ignore[attr-defined]
    kx = _load(out, "kexp").kexp  # type: ignore[attr-defined]
    val = _load(out, "validation").result  # type: ignore[attr-defined]
    P, st = robust_set_plants(G, kx.K_discrete, w, val.overbound_u.weight, val.overbound_z.weight)["P9"]
    plain = st.sub(range(st.n_blocks), unfix=True)
    ts = P.timebase.ts_s  # type: ignore[attr-defined]
    grid = 2 * np.pi * np.geomspace(0.1, 0.98 * 0.5 / ts, 60)
    fine = 2 * np.pi * np.geomspace(0.1, 0.999 * 0.5 / ts, 600)
    rows = []
    t0 = time.perf_counter()
    K, mu, info = dk_iteration(P, plain, DKOptions(omega_rad_s=tuple(grid)))
    rows.append(("inferctl dk_iteration (standard mu)", time.perf_counter() - t0, mu,
                 mu_upper_bound(closed_loop_response(P, K, fine), plain).peak, int(K.nstates),
                 info.stop_reason))
    print(f"ours: {rows[0]}", flush=True)  # dkpy (cvxpy LMIs per line) can take > 20 min here
    import dkpy  # noqa: PLC0415 -- optional dependency (dev lock)

    logging.disable(logging.WARNING)
    dk = dkpy.DkIterFixedOrder(controller_synthesis=dkpy.HinfSynSlicot(),
                               structured_singular_value=dkpy.SsvLmiBisection(),
                               d_scale_fit=dkpy.DScaleFitSlicot(), n_iterations=n_iter, fit_order=4)
    t0 = time.perf_counter()
    # dkpy needs continuous time: the plant's exact inverse-Tustin twin on the prewarped grid,
    # its controller mapped back by Tustin (the same map, so the loops agree on the grid)
    grid_c = (2 / ts) * np.tan(grid * ts / 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Kc, _, mu_d, _, _ = dk.synthesize(_d2c_tustin(P.sys), P.n_y, P.n_u, grid_c,
                                          np.array([[1, 1], [1, 1], [3, 3]]))
    Kd = control.c2d(Kc, ts, method="tustin")
    rows.append((f"dkpy 0.1.9, {n_iter} iterations, D order 4", time.perf_counter() - t0,
                 float(mu_d), mu_upper_bound(closed_loop_response(P, Kd, fine), plain).peak,
                 int(Kd.nstates), "fixed iterations"))
    print("# D-K on the nine-block problem P9, standard mu (Delta_z, Delta_u, 3x3 performance)\n")
    print("| method | time (s) | own peak mu | peak mu, 600-point grid | K states | stop |")
    print("|---|---|---|---|---|---|")
    for label, t, m, f, n, why in rows:
        print(f"| {label} | {t:.1f} | {m:.4f} | {f:.4f} | {n} | {why} |")


if __name__ == "__main__":
    main()
