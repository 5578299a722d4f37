"""Shared helpers of the benchmark scripts: timing, ratio summaries and the results file.

Every script that feeds the README (``bench_norms.py``, ``bench_mu.py``, ``bench_hinfsyn.py``)
prints its table and writes it, with the machine and the load it ran under, to
``benchmarks/results/NAME.md``; ``benchmarks/readme_tables.py`` copies these files into the
README between ``<!-- bench:NAME:begin -->`` and ``<!-- bench:NAME:end -->``.

Import this module *before* numpy: it pins one BLAS/OpenMP thread per process unless the
caller's environment already sets ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import datetime as dt
import importlib.metadata
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

try:
    from threadpoolctl import threadpool_info
except ImportError:  # pragma: no cover - only the footer's BLAS line needs it
    threadpool_info = None

RESULTS_DIR = Path(__file__).resolve().parent / "results"
LOAD_WARN = 0.5  # 1-min load per core above which the file says "loaded machine"


@dataclass(frozen=True)
class Timing:
    """Minimum wall time and minimum CPU time [s] over ``n`` timed calls."""

    wall_s: float
    cpu_s: float
    n: int


def best_time_s(f: Callable[[], object], *, warmup: bool = True, min_repeats: int = 3,
                max_repeats: int = 200, budget_s: float = 0.5) -> Timing:
    """Minimum wall time and minimum CPU time of ``f()`` over repeats.

    Repeats until ``max_repeats`` calls or, after ``min_repeats`` calls, until ``budget_s`` of
    timed calls has been spent.  ``warmup``: one untimed call first (first-call costs such as
    lazy imports and caches are not what is compared).  The minimum is the least load-sensitive
    statistic of a wall time under a shared machine: load only ever adds time, and the many
    repeats of a millisecond call give it many chances to run without being preempted.  The
    process CPU time (all threads of this process) hardly depends on the load at all; with one
    BLAS thread it is the compute time, and the tables give the ratio of both.
    """
    if warmup:
        f()
    wall, cpu, spent, n = math.inf, math.inf, 0.0, 0
    while n < max_repeats and (n < min_repeats or spent < budget_s):
        c, t = time.process_time(), time.perf_counter()
        f()
        dt_s, dc_s = time.perf_counter() - t, time.process_time() - c
        wall, cpu, spent, n = min(wall, dt_s), min(cpu, dc_s), spent + dt_s, n + 1
    return Timing(wall, cpu, n)


@dataclass(frozen=True)
class Spread:
    """Median and range of a sample (of time ratios)."""

    median: float
    lo: float
    hi: float

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        v = [x for x in values if math.isfinite(x)]
        if not v:
            return cls(math.nan, math.nan, math.nan)
        return cls(statistics.median(v), min(v), max(v))

    def fmt(self, digits: int = 2) -> str:
        """``median (min-max)`` with ``digits`` significant digits, ``x`` suffix."""
        if math.isnan(self.median):
            return "-"
        if self.lo == self.hi:
            return f"{_sig(self.median, digits)}x"
        return f"{_sig(self.median, digits)}x ({_sig(self.lo, digits)}-{_sig(self.hi, digits)})"


def _sig(x: float, digits: int) -> str:
    if x >= 10 ** (digits - 1):
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _blas_threads() -> str:
    if threadpool_info is None:
        return "threadpoolctl absent"
    libs = [f"{i['internal_api']} {i['num_threads']}" for i in threadpool_info()
            if i.get("user_api") == "blas"]
    counts = sorted(set(libs))
    return ", ".join(counts) if counts else "no BLAS found"


class Run:
    """The environment of one benchmark run: load at start and end, versions, BLAS threads."""

    def __init__(self, dists: Sequence[str] = ("numpy", "scipy", "control", "slycot")) -> None:
        self.dists = tuple(dists)
        self.start_utc = dt.datetime.now(dt.UTC)
        self.load_start = os.getloadavg()
        self.t0 = time.perf_counter()

    def footer(self) -> str:
        """The environment paragraph, with the load now (end of the run)."""
        load_end = os.getloadavg()
        cores = os.cpu_count() or 1
        busy = max(self.load_start[0], load_end[0]) / cores > LOAD_WARN
        versions = ", ".join(f"{d} {_version(d)}" for d in self.dists)
        load = (f"load average (1/5/15 min) {_fmt_load(self.load_start)} at start, "
                f"{_fmt_load(load_end)} at end on {cores} cores")
        state = ("**loaded machine: timings are slower and noisier than on an idle one**"
                 if busy else "idle machine")
        return (
            f"Run {self.start_utc:%Y-%m-%d %H:%M} UTC, {time.perf_counter() - self.t0:.0f} s; "
            f"{_cpu_model()}, {cores} cores, {platform.system()} {platform.machine()}; "
            f"Python {platform.python_version()}, {versions}; BLAS threads: {_blas_threads()}; "
            f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', 'unset')}; {load}: {state}."
        )


def _fmt_load(load: tuple[float, float, float]) -> str:
    return "/".join(f"{x:.1f}" for x in load)


def publish(name: str, text: str) -> Path:
    """Print ``text`` and write it to ``benchmarks/results/NAME.md`` (newline-terminated)."""
    text = text.rstrip("\n") + "\n"
    sys.stdout.write(text)
    RESULTS_DIR.mkdir(exist_ok=True)
    path = RESULTS_DIR / f"{name}.md"
    path.write_text(text)
    sys.stdout.write(f"\n(written to {path})\n")
    return path
