"""Benchmark: model validation for robust control (thesis Ch. 6) against plain peers.

Setup (self-contained): the twin (default noise, nonlinear bracket on), the engineer's FEM model
(ZOH at 1 kHz) as the model, ``K_exp`` tuned on it, the Sec. 4.5.2 weights (shaped
coordinates, as the pipeline), and the four validation data sets of Sec. 6.2.2 (200 periods
each; 499 + 498 frequencies).

Rows:

* the whole validation (``validate_model``: 4 data sets x both blocks, exact gammas, GSSV
  bisection check, overbounds, bands, truth on the 10x finer grid), wall time;
* the exact smallest gamma (disc geometry) against the *same* convex problem as a cvxpy SOCP
  (``min |Delta|`` subject to ``|c~_q - a~_q Delta| <= vbar_q`` per frequency, all frequencies of
  one data set and block in one SOCP with a separable objective): max difference and time ratio;
* the GSSV bisection (Def. 6.3, Prop. 6.1) against the exact method: max difference, time ratio;
* the overbound (LP on ``|W|^2``, spectral factorization) against a plain peer: baryrat's AAA fit
  of the upper envelope (running maximum over 5 points) as a real rational function of omega,
  at our order and at three times it, then lifted to cover every point.  The peer is not a
  weight (no stability or minimum phase by construction) and, interpolating at a few support
  points, swings between them; it shows what a free-form fit of the same degree gives.

Run: ``PYTHONPATH=src .venv-dev/bin/python benchmarks/bench_validate.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time
import warnings
from dataclasses import dataclass

import control
import numpy as np

from inferctl.design.kexp import KEXP_PARAMS, design_kexp
from inferctl.design.problems import shaped_controller
from inferctl.design.weights import Weights
from inferctl.experiment.datasets import MultisineSpec, run_validation_experiments
from inferctl.plant.fem import engineer_model
from inferctl.plant.twin import DigitalTwin
from inferctl.validate import (
    block_problem,
    datasets_from_experiments,
    dual_youla_identified,
    exact_gamma,
    validate_model,
    youla_grid,
)
from inferctl.validate.ssv import bisection_gamma


@dataclass
class Row:
    what: str
    ours: str
    peer: str
    t_ours: float
    t_peer: float
    note: str


def _setup():
    twin = DigitalTwin.build()
    fem = engineer_model()
    k = design_kexp(fem[1, 0], params=KEXP_PARAMS, crossover_hz=11.0, ts_s=twin.ts_s)
    weights = Weights().for_plant(fem[1, 0])
    dy = dual_youla_identified(control.c2d(fem, twin.ts_s, "zoh"),
                               shaped_controller(k.K_discrete, weights), weights)
    spec = MultisineSpec(ts_s=twin.ts_s, f_min_hz=1.0, f_max_hz=499.0, rms=1.25)
    exps = run_validation_experiments(twin, k.K_discrete, spec, seed=2010, n_periods=210,
                                      n_transient=10)
    return twin, dy, datasets_from_experiments(exps)


def _cvxpy_smallest(pb) -> np.ndarray:
    import cvxpy as cp  # noqa: PLC0415 -- optional dependency

    ct, at, vb = pb.rotated()
    F, n = ct.shape
    x = cp.Variable(F, complex=True)
    cons = [cp.abs(ct[:, q] - cp.multiply(at[:, q], x)) <= vb[:, q] for q in range(n)]
    cp.Problem(cp.Minimize(cp.sum(cp.abs(x))), cons).solve()
    return np.abs(np.asarray(x.value))


def _aaa_peer(w: np.ndarray, g: np.ndarray, w_env: np.ndarray, g_env: np.ndarray,
              degree: int) -> tuple[float, float]:
    """AAA (``degree``) of the upper envelope as a real function of omega, lifted to cover."""
    import baryrat  # noqa: PLC0415 -- optional dependency

    idx = np.argsort(w_env)
    we, ge = w_env[idx], g_env[idx]
    pad = np.concatenate([ge[:2], ge, ge[-2:]])
    up = np.max(np.stack([pad[s:s + ge.size] for s in range(5)]), axis=0)  # running max, 5 pts
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = baryrat.aaa(we, up, mmax=degree + 1)
    mag = np.abs(r(w))
    lift = np.max(np.where(g > 0, g / np.maximum(mag, 1e-300), 0.0))
    ratio = np.abs(r(we))[ge > 0] * lift / ge[ge > 0]
    return float(np.median(ratio)), float(np.percentile(ratio, 90))


def main() -> None:
    twin, dy, ds = _setup()
    rows: list[Row] = []

    t = time.perf_counter()
    res = validate_model(dy, ds, truth=twin.frf)
    t_all = time.perf_counter() - t
    n_freq = sum(d.omega_rad_s.size for d in ds.values())
    rows.append(Row("whole validation (4 data sets, both blocks)", f"{n_freq} freqs", "-", t_all,
                    float("nan"), f"steps {', '.join(f'{k} {v:.2f} s' for k, v in res.timings_s.items())}"))

    t_ex = t_cv = t_bi = 0.0
    d_cv = d_bi = 0.0
    for data in ds.values():
        g = youla_grid(dy, data.omega_rad_s)
        dsh = data.shaped(g.shaping)
        for blk in ("u", "z"):
            pb = block_problem(g, dsh, blk)
            t = time.perf_counter()
            ex = exact_gamma(pb)
            t_ex += time.perf_counter() - t
            t = time.perf_counter()
            cv = _cvxpy_smallest(pb)
            t_cv += time.perf_counter() - t
            t = time.perf_counter()
            bi = bisection_gamma(pb, ex.discs)
            t_bi += time.perf_counter() - t
            scale = np.max(np.abs(ex.discs.centres) + ex.discs.radii, axis=1)
            d_cv = max(d_cv, float(np.max(np.abs(cv - ex.smallest) / scale)))
            d_bi = max(d_bi, float(np.max(np.abs(bi - ex.smallest) / scale)))
    rows.append(Row("smallest gamma: exact discs vs cvxpy SOCP", "exact", "cvxpy", t_ex, t_cv,
                    f"max |diff| / disc scale = {d_cv:.1e} (target 1e-4)"))
    rows.append(Row("smallest gamma: exact discs vs GSSV bisection", "exact", "GSSV bisection",
                    t_ex, t_bi, f"max |diff| / disc scale = {d_bi:.1e}"))

    env = res.envelope
    w_env = 2 * np.pi * env.freqs_hz
    w_all = np.concatenate([d.omega_rad_s for d in ds.values()])
    for blk, ob in (("u", res.overbound_u), ("z", res.overbound_z)):
        g_all = np.concatenate([getattr(d, f"gamma_{blk}_consistent") for d in res.datasets.values()])
        g_env = getattr(env, f"gamma_{blk}_consistent")
        for deg in (ob.order, 3 * ob.order):
            t = time.perf_counter()
            med, p90 = _aaa_peer(w_all, g_all, w_env, g_env, deg)
            t_peer = time.perf_counter() - t
            rows.append(Row(f"overbound W_{blk} (ours order {ob.order})",
                            f"median {ob.tightness_median:.2f}, p90 {ob.tightness_p90:.2f}",
                            f"AAA degree {deg}: median {med:.3g}, p90 {p90:.3g}",
                            res.timings_s["overbounds"] / 2, t_peer,
                            f"ours: stable min-phase W(z), min ratio {ob.min_ratio:.6f}; "
                            "AAA: real rational of omega, no stability/min-phase"))

    print("| step | ours | peer | t ours [s] | t peer [s] | peer / ours | note |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        ratio = r.t_peer / r.t_ours if np.isfinite(r.t_peer) else float("nan")
        print(f"| {r.what} | {r.ours} | {r.peer} | {r.t_ours:.3f} | {r.t_peer:.3f} | {ratio:.1f} "
              f"| {r.note} |")
    cov = res.truth.coverage if res.truth else {}
    print("\ncoverage of the truth:", {k: round(v, 4) for k, v in cov.items()})


if __name__ == "__main__":
    main()
