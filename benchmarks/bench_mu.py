"""Benchmark: D-scaled mu upper bound (and skewed mu), ours vs the cvxpy LMI, over seeds.

Problems: the size of the robust nine-block problem (thesis eq. (6.26), (6.27)): 5x5 closed-loop
responses of a random stable 10-state system (seeds 0-4, ``--seeds``) at 100 and 1000
log-spaced frequencies in [1e-2, 1e2] rad/s, the uncertainty part scaled to peak 0.3.  Structures:

* ``1+1+3``: blocks ``Delta_z`` (1x1), ``Delta_u`` (1x1) and the 3x3 performance block;
* ``rep2+3``: a repeated scalar ``delta I_2`` and a full 3x3 block;
* skewed: ``1+1+3`` with ``Delta_z``, ``Delta_u`` fixed (skewed mu, eq. (7.5)).

Methods:

* ours: :func:`inferctl.robust.mu_upper.mu_upper_bound` / :func:`inferctl.robust.skewed.skewed_mu`
  on all frequencies in one vectorized batch (default tolerance); time = minimum over
  ``REPEATS`` calls after a warm-up call on 5 frequencies;
* LMI: ``M^H X_L M <= t X_R`` by bisection on ``t`` with cvxpy/Clarabel, one frequency at a time
  (``tests/robust/lmi_oracle.py``, relative tolerance 1e-6).

The LMI takes ~0.4 s per frequency for mu and ~5 s for skewed mu on an idle machine, so it is
*not* run at every frequency: per problem it solves ``--lmi-freqs`` frequencies (the peak of our
bound and evenly spaced others; ``--skewed-freqs`` for skewed mu).  Since it treats each
frequency as an independent problem, its time for ``N`` frequencies is taken as ``N`` times its
per-frequency time, and for that per-frequency time the table uses the *fastest* of the solved
frequencies (favours the peer; load only adds time).  The ratio ``LMI time / ours`` (> 1: ours
faster) is this scaled LMI time over our measured batch time; it is given for wall times and
for process CPU times (the same rule applied to ``time.process_time``), which hardly depend on
the machine's load.  "max rel. diff." is the largest
``|ours / LMI - 1|`` over the solved frequencies of all seeds.

Run: ``nice .venv-dev/bin/python benchmarks/bench_mu.py``; writes ``benchmarks/results/mu.md``
(copied into the README by ``benchmarks/readme_tables.py``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from bench_report import Run, Spread, best_time_s, publish

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "robust"))
from lmi_oracle import lmi_upper_bound

from inferctl.robust.blocks import BlockStructure, full_block, repeated_scalar
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skewed_mu

N_FREQS = (100, 1000)
N_SEEDS = 5
REPEATS = 2
LMI_RTOL = 1e-6

NINE = BlockStructure((full_block(1), full_block(1), full_block(3)))
REP = BlockStructure((repeated_scalar(2), full_block(3)))
SKEWED = BlockStructure((full_block(1, fixed=True), full_block(1, fixed=True), full_block(3)))


def problem(n_freq: int = 1000, seed: int = 0) -> np.ndarray:
    """Closed-loop-like responses ``(n_freq, 5, 5)`` of a random stable system."""
    rng = np.random.default_rng(seed)
    n = 10
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    B, C = rng.standard_normal((n, 5)), rng.standard_normal((5, n))
    D = 0.3 * rng.standard_normal((5, 5))
    w = np.logspace(-2, 2, n_freq)
    X = np.linalg.solve(1j * w[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (n_freq, n, 5)))
    M = C @ X + D
    M[:, :2, :2] *= 0.3 / np.max(np.abs(M[:, :2, :2]))  # uncertainty part robustly stable
    return M


def ours_fn(kind: str):
    if kind == "skewed":
        return lambda M: skewed_mu(M, SKEWED).upper
    st = NINE if kind == "1+1+3" else REP
    return lambda M: mu_upper_bound(M, st).value


def lmi_fn(kind: str):
    if kind == "skewed":
        return lambda Mk: lmi_upper_bound(Mk, SKEWED, rtol=LMI_RTOL, skewed=True)
    st = NINE if kind == "1+1+3" else REP
    return lambda Mk: lmi_upper_bound(Mk, st, rtol=LMI_RTOL)


def lmi_indices(values: np.ndarray, k: int) -> list[int]:
    """``k`` frequency indices: the peak of our bound first, then evenly spaced others."""
    peak = int(np.argmax(values))
    spaced = np.linspace(0, values.size - 1, k + 1)[1:-1].round().astype(int) if k > 1 else []
    out = [peak] + [int(i) for i in spaced if int(i) != peak]
    return out[:k]


def measure(kind: str, n_freq: int, seed: int, k_lmi: int) -> dict[str, float]:
    """Our batch time, the LMI's fastest per-frequency time and the max relative difference."""
    M = problem(n_freq, seed)
    f, g = ours_fn(kind), lmi_fn(kind)
    f(M[:5])  # warm-up (first-call costs) on a few frequencies
    vals = []
    t_ours = best_time_s(lambda: vals.append(f(M)), warmup=False, min_repeats=REPEATS,
                         max_repeats=REPEATS)
    ours = np.asarray(vals[-1])
    t_lmi, c_lmi, rel = math.inf, math.inf, 0.0
    for k in lmi_indices(ours, k_lmi):
        c, t = time.process_time(), time.perf_counter()
        ref = g(M[k])
        t_lmi, c_lmi = min(t_lmi, time.perf_counter() - t), min(c_lmi, time.process_time() - c)
        rel = max(rel, abs(ours[k] / ref - 1.0))
    return {"t_ours": t_ours.wall_s, "t_lmi_freq": t_lmi, "rel": rel,
            "ratio": t_lmi * n_freq / t_ours.wall_s, "cpu_ratio": c_lmi * n_freq / t_ours.cpu_s}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=N_SEEDS, help="seeds 0..N-1")
    ap.add_argument("--freqs", type=int, nargs="+", default=list(N_FREQS))
    ap.add_argument("--lmi-freqs", type=int, default=3, help="LMI frequencies per mu problem")
    ap.add_argument("--skewed-freqs", type=int, default=1, help="LMI frequencies per skewed problem")
    ap.add_argument("--name", default="mu", help="results file benchmarks/results/NAME.md")
    args = ap.parse_args()
    run = Run(("numpy", "scipy", "control", "slycot", "cvxpy", "clarabel"))
    labels = {"1+1+3": "mu, 1+1+3 full", "rep2+3": "mu, rep. scalar 2 + full 3",
              "skewed": "skewed mu, 1+1 fixed + 3 full"}
    lines = [
        (f"mu upper bound, `benchmarks/bench_mu.py`: 5x5 responses of random stable 10-state "
         f"systems, {args.seeds} seeds per row. Ours: all frequencies in one batch, minimum of "
         f"{REPEATS} calls. LMI (cvxpy/Clarabel, rtol {LMI_RTOL:g}): solved at "
         f"{args.lmi_freqs} frequencies per problem for mu and {args.skewed_freqs} for skewed mu "
         "(the peak of our bound first); its time for N frequencies is N x its fastest "
         "single-frequency solve (one frequency at a time; it was not run at all N). "
         "**Ratio = LMI time / ours (> 1: ours faster)**, median (min-max) over the seeds, of "
         "wall times and of process CPU times (nearly load-independent); "
         "max rel. diff. = max `|ours / LMI - 1|` over the solved frequencies."),
        "",
        ("| problem | frequencies | problems | ours [s] | ours [ms / freq.] | "
         "LMI [ms / freq.] | LMI time / ours | same, CPU time | LMI solves | max rel. diff. |"),
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for kind, label in labels.items():
        k_lmi = args.skewed_freqs if kind == "skewed" else args.lmi_freqs
        for n_freq in args.freqs:
            res = [measure(kind, n_freq, seed, k_lmi) for seed in range(args.seeds)]
            t_ours = statistics.median(r["t_ours"] for r in res)
            t_lmi = statistics.median(r["t_lmi_freq"] for r in res)
            lines.append(
                f"| {label} | {n_freq} | {len(res)} | {t_ours:.3g} | {1e3 * t_ours / n_freq:.3g} | "
                f"{1e3 * t_lmi:.3g} | {Spread.of([r['ratio'] for r in res]).fmt()} | "
                f"{Spread.of([r['cpu_ratio'] for r in res]).fmt()} | "
                f"{k_lmi * len(res)} | {max(r['rel'] for r in res):.0e} |")
            print(lines[-1], flush=True)
    lines += ["", "Times are medians over the seeds. " + run.footer()]
    print()
    publish(args.name, "\n".join(lines))


if __name__ == "__main__":
    main()
