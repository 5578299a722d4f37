"""Benchmark: D-scaled mu upper bound at 1000 frequencies, ours vs the cvxpy LMI (one run).

Problem: the size of the robust nine-block problem (thesis eq. (6.26), (6.27)): a 5x5 closed
loop with blocks ``Delta_z`` (1x1), ``Delta_u`` (1x1) and the 3x3 performance block, sampled from
a random stable 10-state system at 1000 log-spaced frequencies (seeded).

* ours: :func:`inferctl.robust.mu_upper.mu_upper_bound` (Osborne start, method of centers on the
  generalized eigenvalue problem, all frequencies in one vectorized batch), default tolerance;
  also the skewed-mu upper bound with ``Delta_z``, ``Delta_u`` fixed (eq. (7.5));
* cvxpy: the LMI ``M^H X_L M <= t X_R`` by bisection on ``t`` (Clarabel), one frequency at a
  time (``tests/robust/lmi_oracle.py``), relative tolerance 1e-6.

Agreement: ``max |ours / lmi - 1|`` (goal 1e-3).  Run:
``.venv-dev/bin/python benchmarks/bench_mu.py [--n-lmi N]`` (N frequencies for the LMI,
default all 1000; the LMI time is then extrapolated and marked so).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "robust"))
from lmi_oracle import lmi_upper_bound

from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skewed_mu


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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n-lmi", type=int, default=1000)
    args = ap.parse_args()
    M = problem()
    st = BlockStructure((full_block(1), full_block(1), full_block(3)))
    sk = BlockStructure((full_block(1, fixed=True), full_block(1, fixed=True), full_block(3)))
    t0 = time.perf_counter()
    ours = mu_upper_bound(M, st).value
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    ours_s = skewed_mu(M, sk).upper
    t_ours_s = time.perf_counter() - t0
    idx = np.linspace(0, M.shape[0] - 1, min(args.n_lmi, M.shape[0])).round().astype(int)
    t0 = time.perf_counter()
    ref = np.array([lmi_upper_bound(M[k], st, rtol=1e-6) for k in idx])
    t_lmi = (time.perf_counter() - t0) * M.shape[0] / idx.size
    n_sk = min(50, idx.size)
    t0 = time.perf_counter()
    ref_s = np.array([lmi_upper_bound(M[k], sk, rtol=1e-6, skewed=True) for k in idx[:n_sk]])
    t_lmi_s = (time.perf_counter() - t0) * M.shape[0] / n_sk
    err = float(np.max(np.abs(ours[idx] / ref - 1)))
    err_s = float(np.max(np.abs(ours_s[idx[:n_sk]] / ref_s - 1)))
    ext = "" if idx.size == M.shape[0] else f" (extrapolated from {idx.size})"
    print(f"# mu upper bound, 5x5, blocks 1x1 + 1x1 + 3x3, {M.shape[0]} frequencies\n")
    print("| method | time (s) | max rel. diff. to LMI | speed ratio |")
    print("|---|---|---|---|")
    print(f"| ours, mu | {t_ours:.3f} | {err:.1e} | {t_lmi / t_ours:.0f}x |")
    print(f"| cvxpy LMI (Clarabel), mu | {t_lmi:.1f}{ext} | 0 | 1 |")
    print(f"| ours, skewed mu | {t_ours_s:.3f} | {err_s:.1e} | {t_lmi_s / t_ours_s:.0f}x |")
    print(f"| cvxpy LMI, skewed mu | {t_lmi_s:.1f} (extrapolated from {n_sk}) | 0 | 1 |")


if __name__ == "__main__":
    main()
