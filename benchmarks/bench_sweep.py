"""Sweep throughput: two Dask workers against the same variants run one after another.

Runs the same variants (seeds of the default twin, a 300 s experiment, up to the
stage ``--until``: the nominal designs by default) twice in one process: sequentially
with :func:`inferctl.pipeline.sweep.run_variant`, then through
:func:`inferctl.pipeline.sweep.run_sweep` on a two-worker ``LocalCluster`` (cluster start-up
included), each in a fresh output folder (no cache).  Prints a markdown
table with the throughput ratio (goal: >= 1.8 on two free cores).

    PYTHONPATH=src python benchmarks/bench_sweep.py --variants 4 --until nominal
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from inferctl.pipeline.sweep import SweepOptions, run_sweep, run_variant
from inferctl.pipeline.sweep_spec import sweep_from_dict


def main() -> None:
    """Run the benchmark and print the table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--variants", type=int, default=4)
    ap.add_argument("--until", default="nominal")
    ap.add_argument("--duration", type=float, default=300.0)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    spec = sweep_from_dict({"sweep": {
        "name": "bench", "seeds": list(range(2010, 2010 + args.variants)),
        "base": {"experiment.duration_s": args.duration, "identification.order": 9}}})
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        seq = [run_variant(v.name, v.overrides, None, str(root / "seq" / v.name),
                           until=args.until) for v in spec.variants]
        t_seq = time.perf_counter() - t0
        t0 = time.perf_counter()
        par = run_sweep(spec, root / "par", SweepOptions(n_workers=2, until=args.until,
                                                         progress=False, resume=False))
        t_par = time.perf_counter() - t0
    ok_seq = sum(r["status"] == "ok" for r in seq)
    ok_par = sum(r["status"] == "ok" for r in par.rows)
    n = len(spec.variants)
    print(f"| run | variants ok | wall time [s] | variants/min |\n|---|---|---|---|\n"
          f"| sequential (one process) | {ok_seq}/{n} | {t_seq:.1f} | {60 * n / t_seq:.2f} |\n"
          f"| Dask LocalCluster, 2 workers | {ok_par}/{n} | {t_par:.1f} | {60 * n / t_par:.2f} |\n"
          f"| **throughput ratio** | | | **{t_seq / t_par:.2f}x** |\n"
          f"\nper-variant time [s]: sequential {[round(r['elapsed_s'], 1) for r in seq]}, "
          f"on the workers {[round(r.get('elapsed_s', float('nan')), 1) for r in par.rows]}"
          f"\nload average at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
