"""Benchmark: control-relevant coprime-factor fit (thesis Sec. 4.4) vs vector fitting and AAA.

Same data for all three: the control-relevant factors ``[Nz; Ny; D]`` (eq. (4.8)) of a
beam-like plant (modes 4.5, 10, 35, 185, 430 Hz, 1 % damping, ZOH at 1 kHz, one-sample
delay) under a lead-lag-integrator K_exp with 11 Hz crossover, ``De`` from the co-inner
LCF of ``H = [1.25 K, K, 1]`` (``inferctl.lti.coprime.coinner_lcf``); grid 1..499 Hz.

* ours: ``fit_control_relevant`` at order 9, up to 50 Lawson iterations then the
  trust-region LP polish of the max error (one common denominator, the RMFD of Sec. 4.4;
  minimizes the grid H-infinity error, eq. (4.9)); also without the polish, and the plain
  least-squares start (``LawsonOptions(n_lawson=1)``);
* scikit-rf ``VectorFitting`` (continuous s, 9 poles: 1 real + 4 complex pairs, common to
  the three responses; least squares);
* baryrat ``aaa``, one scalar AAA fit *per row* (three different denominators): degree 9
  per row (27 poles in all: more freedom than one common degree-9 denominator) and degree
  3 per row (9 poles in all).

Error: ``max_k ||W (F_k - F_model,k)||_2`` with ``W = diag(1.25, 1, 1)`` (the criterion).
BLAS threads are pinned to one (``OPENBLAS_NUM_THREADS=1``) before numpy is imported: on
small, shared machines multithreaded BLAS on tall-skinny problems is much slower.

Run: ``.venv/bin/python benchmarks/bench_fit.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identify"))
from identify_support import make_case

from inferctl.identify import (
    FitOptions,
    LawsonOptions,
    PolishOptions,
    control_relevant_factors,
    fit_control_relevant,
)

ORDER = 9
W = np.diag([1.25, 1.0, 1.0])


def hinf_err(F: np.ndarray, Fm: np.ndarray) -> float:
    return float(np.max(np.linalg.norm((F - Fm) @ W.T, axis=1)))


def timed(fn, repeat: int = 3):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    freqs = np.arange(1.0, 500.0)
    case = make_case(freqs)
    fac = control_relevant_factors(case.cl, case.De, W=np.diag(W))
    F = fac.data.data[:, :, 0]
    z = np.exp(1j * case.omega * 1e-3)
    rows = []

    no_polish = PolishOptions(max_iter=0)
    variants = [
        ("inferctl Lawson+SK+GN+polish (RMFD)", FitOptions(lawson=LawsonOptions(n_lawson=50))),
        ("inferctl Lawson+SK+GN, no polish", FitOptions(lawson=LawsonOptions(n_lawson=50), polish=no_polish)),
        ("inferctl SK+GN, no Lawson (H2)", FitOptions(lawson=LawsonOptions(n_lawson=1), polish=no_polish)),
    ]
    fits = []
    for name, opts in variants:
        t, f = timed(lambda o=opts: fit_control_relevant(fac, case.De, case.Ne2, 1.0, order=ORDER, options=o))
        rows.append((name, t, f.hinf_fit_error))
        fits.append(f)
    fit = fits[0]

    try:
        import skrf  # noqa: PLC0415 -- optional dependency
        from skrf.vectorFitting import VectorFitting  # noqa: PLC0415 -- optional dependency

        s = np.zeros((freqs.size, 3, 3), dtype=complex)
        s[:, :, 0] = F
        ntw = skrf.Network(frequency=skrf.Frequency.from_f(freqs, unit="hz"), s=s)

        def vf():
            v = VectorFitting(ntw)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                v.vector_fit(n_poles_real=1, n_poles_cmplx=4, init_pole_spacing="lin")
            return np.stack([v.get_model_response(i, 0, freqs) for i in range(3)], axis=1)

        t, Fv = timed(vf)
        rows.append(("scikit-rf VectorFitting (9 poles)", t, hinf_err(F, Fv)))
    except ImportError:
        print("scikit-rf not installed: skipped")

    try:
        import baryrat  # noqa: PLC0415 -- optional dependency

        def aaa(deg: int):
            return np.stack([baryrat.aaa(z, F[:, i], tol=0, mmax=deg + 1)(z) for i in range(3)], 1)

        t, Fa = timed(lambda: aaa(ORDER))
        rows.append(("baryrat AAA (deg 9 per row, 27 poles)", t, hinf_err(F, Fa)))
        t, Fa = timed(lambda: aaa(ORDER // 3))
        rows.append(("baryrat AAA (deg 3 per row, 9 poles)", t, hinf_err(F, Fa)))
    except ImportError:
        print("baryrat not installed: skipped")

    ours_t, ours_e = rows[0][1], rows[0][2]
    print(f"\nControl-relevant factor fit, order {ORDER}, {freqs.size} frequencies, ts = 1 ms\n")
    print("| method | time [s] | H-inf error | time / ours | error / ours |")
    print("|---|---:|---:|---:|---:|")
    for name, t, e in rows:
        print(f"| {name} | {t:.4f} | {e:.4e} | {t / ours_t:.2f} | {e / ours_e:.2f} |")
    print(
        f"\nours: n_par = {fit.n_par}, Lawson iterations {fit.n_iter} (best {fit.best_iteration}),"
        f" {fit.n_equiripple_1pct} local maxima within 1 %, cond = {fit.condition_number:.3g},"
        f" polish {fit.hinf_polish_per_iteration.size} iterations"
    )


if __name__ == "__main__":
    main()
