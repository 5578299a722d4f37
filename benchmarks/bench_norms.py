"""Benchmark: inferctl hinf_norm vs SLICOT AB13DD (slycot) and python-control ``norm(sys, "inf")``.

Rows: a random stable 100-state system (``control.rss``, 2 inputs, 2 outputs, seed 1), a
100-state lightly damped modal system (50 modes, natural frequencies uniform in [1, 1000] rad/s,
damping uniform in [1e-4, 1e-2], random B and C, seed 0), both continuous and discretized by
zero-order hold, and two smaller systems.  Times are the minimum over repeated calls in one
process (ms, single-threaded BLAS); "ratio" is AB13DD time / ours (> 1: ours faster); "rel. diff"
is ``|ours - AB13DD| / AB13DD``.  python-control's ``norm(sys, "inf", method="scipy")`` (its own
Hamiltonian bisection, used when slycot is absent; ``tol=1e-10``) is timed once per row; it
returns ``inf`` when a pole is within ``1e-8`` of the unit circle (``numpy.isclose``).

Run: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 .venv-dev/bin/python benchmarks/bench_norms.py``.
"""

import math
import time
import warnings

import control
import numpy as np

from inferctl.lti.norms import hinf_norm

try:
    import slycot
except ImportError:  # pragma: no cover - the benchmark needs the oracle
    slycot = None

REPEATS = 30


def modal_system(n_modes, seed=0, zeta=(1e-4, 1e-2)):
    rng = np.random.default_rng(seed)
    wn = np.sort(rng.uniform(1.0, 1000.0, n_modes))
    z = rng.uniform(*zeta, n_modes)
    A = np.zeros((2 * n_modes, 2 * n_modes))
    for k, (w, zz) in enumerate(zip(wn, z, strict=True)):
        A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] = [[0.0, 1.0], [-w * w, -2.0 * zz * w]]
    B = rng.standard_normal((2 * n_modes, 2))
    C = rng.standard_normal((2, 2 * n_modes))
    return control.ss(A, B, C, np.zeros((2, 2)))


def random_system(n, p, m, seed):
    np.random.seed(seed)  # noqa: NPY002 - control.rss draws from numpy's global generator
    return control.rss(n, p, m)


def cases():
    rss = random_system(100, 2, 2, 1)
    modal = modal_system(50)
    small = random_system(20, 1, 1, 3)
    mimo = random_system(40, 4, 4, 4)
    return [
        ("random rss", rss),
        ("random rss (ZOH, 0.01 s)", control.c2d(rss, 0.01)),
        ("lightly damped modal", modal),
        ("lightly damped modal (ZOH, 1e-4 s)", control.c2d(modal, 1e-4)),
        ("random rss SISO", small),
        ("random rss 4x4", mimo),
    ]


def ab13dd(sys):
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    p, m = D.shape
    dico = "D" if sys.isdtime(strict=True) else "C"
    return slycot.ab13dd(dico, "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, tol=1e-12)[0]


def best_ms(f, repeats=REPEATS):
    f()
    t_min = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        t_min = min(t_min, time.perf_counter() - t)
    return 1e3 * t_min


def pc_norm_ms(sys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        val = control.norm(sys, "inf", tol=1e-10, method="scipy")
        return 1e3 * (time.perf_counter() - t), float(val)


def main():
    print("| case | states | ours [ms] | AB13DD [ms] | ratio | rel. diff | python-control scipy [ms] "
          "| its rel. diff |")
    print("|---|---|---|---|---|---|---|---|")
    for name, sys in cases():
        ours = hinf_norm(sys).value
        t_ours = best_ms(lambda s=sys: hinf_norm(s))
        if slycot is None:
            ref, t_ref, ratio, diff = math.nan, math.nan, math.nan, math.nan
        else:
            ref = ab13dd(sys)
            t_ref = best_ms(lambda s=sys: ab13dd(s))
            ratio, diff = t_ref / t_ours, abs(ours - ref) / ref
        t_pc, v_pc = pc_norm_ms(sys)
        pc_diff = "inf returned" if math.isinf(v_pc) else f"{abs(v_pc - ours) / ours:.1e}"
        print(f"| {name} | {sys.nstates} | {t_ours:.2f} | {t_ref:.2f} | {ratio:.2f}x | {diff:.1e} | "
              f"{t_pc:.0f} | {pc_diff} |")


if __name__ == "__main__":
    main()
