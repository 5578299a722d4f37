"""Benchmark: inferctl ``hinf_norm`` vs SLICOT AB13DD (slycot) and python-control's scipy method.

Each row is a *family* of problems: one system class at one size, over several seeds.

* random rss: ``control.rss(n, 2, 2)`` (random stable poles, 2 inputs, 2 outputs), seeded;
* random rss, ZOH: the same systems discretized by zero-order hold, ``ts = 0.01 s``;
* lightly damped modal: ``n / 2`` modes, natural frequencies uniform in [1, 1000] rad/s, damping
  uniform in [1e-4, 1e-2], random ``B``, ``C`` (2 inputs, 2 outputs), seeded.

Sizes 10, 20, 40, 80, 160 states, seeds 1-5 (``--sizes``, ``--seeds``).  Per problem, the time
of ours and of AB13DD is the minimum over repeated calls (one untimed warm-up call; at least 3
and at most 200 calls, stopping after 0.5 s of calls), single-threaded BLAS; both the wall time
and the process CPU time are minimized, and the table gives the AB13DD ratio of both.  python-control's
``norm(sys, "inf", tol=1e-10, method="scipy")`` (its Hamiltonian bisection, used when slycot is
absent) takes seconds at 160 states, so it is timed without warm-up, minimum over at most 3
calls within 1 s (a single call when one takes longer).  The table gives, per family and size,
the median and the min-max over the seeds of ``peer time / ours`` (> 1: ours faster) and the
largest relative difference ``|value - AB13DD| / AB13DD`` (AB13DD at ``tol = 1e-12`` is the
reference).  python-control returns ``inf`` when a pole lies within ``1e-8`` of the stability
boundary; such problems are counted, not averaged, and so are problems whose value differs from
AB13DD's by more than ``AGREE = 1e-6`` relative, and, as "low", values below the certified lower
bound ``sigma_max(G)`` evaluated at the peak frequencies that ours and AB13DD report (by more
than ``LOW_TOL = 1e-6`` relative): a "low" value has missed the peak.

Run: ``nice .venv-dev/bin/python benchmarks/bench_norms.py``; writes
``benchmarks/results/norms.md`` (copied into the README by ``benchmarks/readme_tables.py``).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import math
import statistics
import warnings

import control
import numpy as np

from bench_report import Run, Spread, best_time_s, publish
from inferctl.lti.norms import hinf_norm

try:
    import slycot
except ImportError:  # pragma: no cover - the benchmark needs the oracle
    slycot = None

SIZES = (10, 20, 40, 80, 160)
N_SEEDS = 5
AGREE = 1e-6  # a relative difference above this is counted as a disagreement in the table
LOW_TOL = 1e-6  # "low": below the certified lower bound by more than this (far above rounding)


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


FAMILIES = {
    "random rss": lambda n, seed: random_system(n, 2, 2, seed),
    "random rss, ZOH 0.01 s": lambda n, seed: control.c2d(random_system(n, 2, 2, seed), 0.01),
    "lightly damped modal": lambda n, seed: modal_system(n // 2, seed),
}


def ab13dd(sys, *, peak=False):
    """AB13DD's norm (and its peak frequency: rad/s, or rad/sample when discrete)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    p, m = D.shape
    dico = "D" if sys.isdtime(strict=True) else "C"
    val, fpeak = slycot.ab13dd(dico, "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, tol=1e-12)
    return (val, fpeak) if peak else val


def gain(sys, z):
    """``sigma_max(C (z I - A)^-1 B + D)``; ``z = inf``: ``sigma_max(D)``."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    if not np.isfinite(z):
        return float(np.linalg.norm(D, 2))
    return float(np.linalg.norm(C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D, 2))


def certified_lower(sys, ours_peak_hz, ref_peak):
    """A certified lower bound of the norm: the gain at the two reported peak frequencies."""
    if sys.isdtime(strict=True):
        z_ours = np.exp(2j * np.pi * ours_peak_hz * sys.dt)
        z_ref = np.exp(1j * ref_peak)
    else:
        z_ours, z_ref = 2j * np.pi * ours_peak_hz, 1j * ref_peak
    return max(gain(sys, z_ours), gain(sys, z_ref))


def pc_norm(sys):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(control.norm(sys, "inf", tol=1e-10, method="scipy"))


def measure(sys):
    """Times [s] and values of ours, AB13DD and python-control on one system."""
    res = hinf_norm(sys)
    t_ours = best_time_s(lambda: hinf_norm(sys))
    ref, ref_peak = ab13dd(sys, peak=True)
    t_ref = best_time_s(lambda: ab13dd(sys))
    vals = []
    t_pc = best_time_s(lambda: vals.append(pc_norm(sys)), warmup=False, min_repeats=1,
                          max_repeats=3, budget_s=1.0)
    return {"t_ours": t_ours.wall_s, "t_ref": t_ref.wall_s, "t_pc": t_pc.wall_s,
            "cpu_ratio": t_ref.cpu_s / t_ours.cpu_s, "ours": res.value, "ref": ref,
            "pc": vals[0], "lower": certified_lower(sys, res.peak_hz, ref_peak)}


def rel_diff(values, results):
    """``max |value - AB13DD| / AB13DD`` over the finite values, and the counts of the notes."""
    pairs = [(v, r) for v, r in zip(values, results, strict=True) if math.isfinite(v)]
    if not pairs:
        return "-"
    rel = [abs(v - r["ref"]) / r["ref"] for v, r in pairs]
    txt = f"{max(rel):.0e}"
    notes = []
    if (k := sum(x > AGREE for x in rel)) > 0:
        notes.append(f"{k} > 1e-6")
    if (k := sum(v < r["lower"] * (1 - LOW_TOL) for v, r in pairs)) > 0:
        notes.append(f"{k} low")
    if (k := len(values) - len(pairs)) > 0:
        notes.append(f"{k} inf")
    return txt + (f" ({', '.join(notes)})" if notes else "")


def row(family, n, results):
    rel = rel_diff([r["ours"] for r in results], results)
    pc_rel = rel_diff([r["pc"] for r in results], results)
    med_ms = 1e3 * statistics.median(r["t_ours"] for r in results)
    ref_ms = 1e3 * statistics.median(r["t_ref"] for r in results)
    return (f"| {family} | {n} | {len(results)} | {med_ms:.3g} | {ref_ms:.3g} | "
            f"{Spread.of([r['t_ref'] / r['t_ours'] for r in results]).fmt()} | "
            f"{Spread.of([r['cpu_ratio'] for r in results]).fmt()} | {rel} | "
            f"{Spread.of([r['t_pc'] / r['t_ours'] for r in results]).fmt()} | {pc_rel} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--seeds", type=int, default=N_SEEDS, help="seeds 1..N per size")
    ap.add_argument("--name", default="norms", help="results file benchmarks/results/NAME.md")
    args = ap.parse_args()
    if slycot is None:
        raise SystemExit("bench_norms needs slycot (the AB13DD reference)")
    run = Run()
    seeds = range(1, args.seeds + 1)
    lines = [
        (f"H-infinity norm, `benchmarks/bench_norms.py`: {args.seeds} seeds per row; times are the "
         "median over the seeds of each problem's minimum over repeats; **ratio = peer time / ours "
         "(> 1: ours faster)**, median (min-max) over the seeds, of wall times and, for AB13DD, "
         "also of the process CPU times (nearly load-independent); rel. diff. = max over the seeds "
         'of `|value - AB13DD| / AB13DD`, "(k > 1e-6)": k problems differ by more than 1e-6, '
         '"k low": k values lie more than 1e-6 below the gain at the peak frequency that AB13DD or ours '
         "report (a missed peak)."),
        "",
        ("| system family | states | problems | ours [ms] | AB13DD [ms] | AB13DD time / ours | "
         "same, CPU time | rel. diff. ours | python-control scipy time / ours | "
         "rel. diff. python-control |"),
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    all_ratios, all_cpu = {}, {}
    for family, make in FAMILIES.items():
        for n in args.sizes:
            results = [measure(make(n, seed)) for seed in seeds]
            lines.append(row(family, n, results))
            all_ratios.setdefault(family, []).extend(r["t_ref"] / r["t_ours"] for r in results)
            all_cpu.setdefault(family, []).extend(r["cpu_ratio"] for r in results)
            print(lines[-1], flush=True)
    lines += ["", "AB13DD time / ours over all sizes, wall (CPU): " + "; ".join(
        f"{fam} {Spread.of(v).fmt()} ({Spread.of(all_cpu[fam]).fmt()})"
        for fam, v in all_ratios.items()) + "."]
    lines += ["", run.footer()]
    print()
    publish(args.name, "\n".join(lines))


if __name__ == "__main__":
    main()
