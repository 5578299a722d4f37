"""Command-line interface: ``inferctl run | config | twin | cache``.

Frequencies on the command line and in the configuration are in Hz.  A user's mistake never
shows a traceback: every failure is one line ``inferctl CMD: error: ...`` and an exit code
from :data:`EXIT_CODES` (``--debug`` shows the traceback).

Start-up: the parser and every ``--help`` use only the standard library and
:mod:`inferctl.cli._help_data` (a checked snapshot of the stage graph), so they answer in a
fraction of a second; a command imports the numerical stack (numpy, scipy, python-control,
numba, matplotlib, dask) only when it runs, inside its handler.  Before that, :func:`main`
applies the thread policy (:mod:`inferctl._threads`: one BLAS thread per process unless the
user chose otherwise), so the BLAS libraries load with it.
"""

# The handlers import the numerical stack inside their bodies: that is the point (lazy start-up).
# ruff: noqa: PLC0415

from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from inferctl._threads import ThreadPolicy, apply_thread_policy, parse_thread_count
from inferctl._version import __version__
from inferctl.cli._help_data import (
    DEFAULT_CACHE_MAX_MB,
    MIMO_STAGE_NAMES,
    PLANT_KINDS,
    STAGE_NAMES,
    STAGE_TABLE_TEXT,
)
from inferctl.cli.iterate_cmd import add_iterate_parser, cmd_iterate

__all__ = ["EXIT_CODES", "main"]

#: Exit codes of the ``inferctl`` command (also in ``--help`` and the README).
EXIT_CODES = {
    0: "success",
    1: "the computation failed (an inferctl error while running a stage)",
    2: "usage error (unknown command or option, bad option value, a command whose optional extra "
       "is not installed)",
    3: "invalid configuration (file or value), found before any computing",
    4: "output folder unusable (a file, not writable, or locked by another run)",
    70: "internal error (a bug: please report it with the output of --debug)",
    130: "interrupted (Ctrl-C); finished stages stay cached",
}
_EXIT_TEXT = "exit codes:\n" + "\n".join(f"  {k:<4} {v}" for k, v in EXIT_CODES.items())

_DESCRIPTION = """\
inferctl: identification for robust inferential control (Grassens 2010) on a digital twin
of the flexible-beam setup.  The beam is driven at u = a1 = a3, measured at y = (s1+s3)/2,
and controlled for the unmeasured point z = s2.

  inferctl run          the whole method on the twin, writes report.html and results.json
  inferctl config       print the default configuration (TOML, frequencies in Hz)
  inferctl twin         print the twin's eigenfrequencies and features
  inferctl plan         write the experiments for your own setup (signals, K_exp, manifest)

  inferctl cache        show or prune the stage cache of an output folder
  inferctl sweep        run variants of the configuration in parallel (Dask), with a summary

Run 'inferctl <command> --help' for the options of each command.
"""

_RUN_HELP = f"""\
Run the method end to end on the digital twin or on recorded data (thesis Ch. 2-7),
stage by stage:

{STAGE_TABLE_TEXT}

Stage results are cached in OUT/cache keyed by their inputs, so a changed weight recomputes
only what depends on it ('--stages' lists the graph, '--until STAGE' stops after a stage).
Writes OUT/report.html (self-contained), OUT/results.json, OUT/controllers/ and
OUT/manifest.json (run id and SHA-256 of each file) as one unit: they are staged and swapped in
together, so OUT holds either the previous complete output or the new one.  OUT is locked while
a run uses it.  Default OUT: ./out (of the current folder); 'bash scripts/run' uses the
repository's out/ unless --out is given.

BLAS threads: one per process by default (the method's dense problems are small; on a busy
machine threaded BLAS makes them many times slower).  OMP_NUM_THREADS, OPENBLAS_NUM_THREADS
or MKL_NUM_THREADS, if set, are respected; --blas-threads N overrides both.
"""


class _Parser(argparse.ArgumentParser):
    """argparse with the exit codes in every help and usage errors as one line, exit 2."""

    def error(self, message: str) -> Any:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _help(parser: argparse.ArgumentParser, **kw: Any) -> dict[str, Any]:
    return {"epilog": _EXIT_TEXT, "formatter_class": argparse.RawDescriptionHelpFormatter, **kw}


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--debug", action="store_true", help="show the full traceback of an error")


def _thread_count(text: str) -> int:
    try:
        return parse_thread_count(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from exc


def _threads_option(p: argparse.ArgumentParser, default: Any = argparse.SUPPRESS) -> None:
    # SUPPRESS in the commands: 'inferctl --blas-threads 2 run' is not overwritten by run's default
    p.add_argument("--blas-threads", type=_thread_count, default=default, metavar="N",
                   help="BLAS/OpenMP threads per process (default: 1, unless OMP_NUM_THREADS, "
                        "OPENBLAS_NUM_THREADS or MKL_NUM_THREADS is set, which is then respected); "
                        "more threads make the method's small dense solves slower on a busy machine")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="inferctl", description=_DESCRIPTION, epilog=_EXIT_TEXT,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    _common(parser)
    _threads_option(parser, default=None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser("run", help="run the whole method on the twin and write the report",
                         **_help(parser, description=_RUN_HELP))
    _common(run)
    _threads_option(run)
    run.add_argument("--out", type=Path, default=Path("out"),
                     help="output folder for report.html, results.json and the cache (default: ./out)")
    run.add_argument("--config", type=Path, default=None,
                     help="TOML file merged over the defaults (see 'inferctl config')")
    run.add_argument("--seed", default=None, metavar="INT",
                     help="master seed, an integer >= 0 (default: the config's, 2010); same seed, "
                          "same results")
    run.add_argument("--duration", default=None, metavar="SECONDS",
                     help="identification experiment length in s, a whole number of periods "
                          "(default 1200, as in the thesis)")
    run.add_argument("--order", default=None,
                     help="identified model order, an integer (the thesis used 9) or 'auto' "
                          "(default: chosen by the order scan over identification.order_range)")
    run.add_argument("--no-cache", action="store_true", help="recompute every stage")
    run.add_argument("--cache-max-mb", default=str(DEFAULT_CACHE_MAX_MB), metavar="MB",
                     help="size cap of OUT/cache: least recently used entries beyond it are removed "
                          f"after the run (default {DEFAULT_CACHE_MAX_MB:g}; 0 keeps only this run's)")
    run.add_argument("--until", choices=STAGE_NAMES + MIMO_STAGE_NAMES, default=None,
                     metavar="STAGE",
                     help="stop after this stage; results and report hold the stages run "
                          f"(one of: {', '.join(STAGE_NAMES)}; with [plant] channels not "
                          f"\"siso\": {', '.join(MIMO_STAGE_NAMES)})")
    run.add_argument("--stages", action="store_true",
                     help="list the stages (name, thesis reference, what each needs) and exit")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--plant", choices=PLANT_KINDS, default=None,
                     help="run on the digital twin or on recorded data (--data); overrides "
                          "plant.kind of the config (default: twin)")
    run.add_argument("--data", type=Path, default=None, metavar="DIR",
                     help="the plan folder of 'inferctl plan' with the records in DIR/records/ "
                          "(checked against the plan before the run); implies --plant recorded "
                          "and overrides plant.data_dir of the config")
    _add_plan_parser(sub, parser)
    add_iterate_parser(sub, _common, _help(parser))  # issue 21
    _threads_option(sub.choices["iterate"])

    cfg = sub.add_parser(
        "config", help="print the default configuration, or check a file",
        **_help(parser, description="Print the default configuration as TOML with a comment per key "
                "(unit, meaning, allowed range; frequencies in Hz, times in s). Save it, edit it, and "
                "pass it with 'inferctl run --config FILE'."))
    _common(cfg)
    cfg.add_argument("--config", type=Path, default=None,
                     help="print this file merged over the defaults instead")
    cfg.add_argument("--check", type=Path, default=None, metavar="FILE",
                     help="only validate FILE (every problem on its own line); exit 0 if valid, 3 if not")

    twin = sub.add_parser(
        "twin", help="print the digital twin's modes and features",
        **_help(parser, description="Print the eigenfrequencies (Hz) of the digital twin and of the "
                "engineer's FEM model, and the twin's main parameters."))
    _common(twin)
    twin.add_argument("--config", type=Path, default=None, help="configuration file")
    _threads_option(twin)

    cache = sub.add_parser(
        "cache", help="show the size of the stage cache or prune it",
        **_help(parser, description="OUT/cache holds one pickle per stage and configuration (about "
                "11 MB for the default run: 10.7 MB in 9 entries, measured on 2026-12-22). "
                "'inferctl cache prune' removes every entry the last "
                "run of OUT did not use (or, with --max-mb, the least recently used beyond the cap)."))
    _common(cache)
    cache.add_argument("action", choices=("info", "prune"), help="info: print the size; prune: remove")
    cache.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: ./out)")
    cache.add_argument("--max-mb", default=None, metavar="MB",
                       help="keep the most recently used entries up to this size")
    _add_sweep_parser(sub, parser)
    return parser


def _add_sweep_parser(sub: Any, parser: argparse.ArgumentParser) -> None:
    sw = sub.add_parser(
        "sweep", help="run variants of the configuration in parallel on Dask (extra inferctl[sweep])",
        **_help(parser, description="Run every variant of a sweep TOML (a product of [[sweep.axis]] "
                "values and seeds, or a list of [[sweep.variant]]; format in docs/SWEEP.md) as the "
                "normal pipeline, each in OUT/variants/NAME with its own cache, on a Dask cluster. "
                "Failures are recorded per variant; finished variants are skipped on a second run. "
                "Writes OUT/summary.csv, OUT/summary.parquet and OUT/sweep.html.  Needs the optional "
                "extra: pip install 'inferctl[sweep]' (dask, distributed, pyarrow)."))
    _common(sw)
    sw.add_argument("sweep_file", type=Path, help="the sweep TOML")
    sw.add_argument("--out", type=Path, default=Path("out-sweep"), help="output folder")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="address of an existing Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, default=2, help="workers of the local cluster")
    sw.add_argument("--no-resume", action="store_true", help="rerun finished variants")
    sw.add_argument("--retry-failed", action="store_true", help="rerun variants that failed")
    sw.add_argument("--until", choices=STAGE_NAMES, default=None, metavar="STAGE",
                    help="last stage of every variant")
    sw.add_argument("--quiet", action="store_true",
                    help="no progress (a bar on a terminal, timestamped lines otherwise)")
    _threads_option(sw)


#: The modules of the optional extra ``inferctl[sweep]`` and the line printed when one is missing.
SWEEP_EXTRA_MODULES = ("dask", "distributed", "pyarrow")
SWEEP_EXTRA_MISSING = """inferctl sweep needs the optional extra "sweep": pip install 'inferctl[sweep]'"""


def _cmd_sweep(args: argparse.Namespace) -> int:
    try:
        from inferctl.pipeline.sweep import SweepOptions, run_sweep
    except ImportError as exc:
        if (exc.name or "").split(".")[0] not in SWEEP_EXTRA_MODULES:
            raise
        if getattr(args, "debug", False):
            traceback.print_exception(exc)
        sys.stderr.write(SWEEP_EXTRA_MISSING + "\n")
        return 2
    from inferctl.pipeline.sweep_spec import load_sweep

    spec = load_sweep(args.sweep_file)
    res = run_sweep(spec, args.out, SweepOptions(
        scheduler=args.scheduler, n_workers=args.workers, resume=not args.no_resume,
        retry_failed=args.retry_failed, until=args.until, progress=not args.quiet,
        blas_threads=getattr(args, "blas_threads", None)))
    n_bad = sum(r.get("status") != "ok" for r in res.rows)
    sys.stdout.write(f"variants: {len(res.rows)} ({len(res.skipped)} skipped as finished, "
                     f"{n_bad} failed)\nsummary: {res.csv_path}\n         {res.parquet_path}\n"
                     f"report:  {res.report_path}\n")
    return 0


def _add_plan_parser(sub: Any, parser: argparse.ArgumentParser) -> None:
    plan = sub.add_parser(
        "plan", help="write the experiments for a real setup (signals, K_exp, manifest)",
        **_help(parser, description="Write everything the real-time target needs: the excitation "
                "r_u of the pilot, identification and validation experiments (Sec. 2.2.3, 6.2.2) "
                "as CSV and .npz, K_exp as a controller file (JSON, C header, .mat) and "
                "manifest.json (which signal goes where, sampling time, units, sign convention, "
                "the record file each experiment must come back as).  Run it once, run the pilot "
                "with K_exp_pilot, save records/pilot.npz, and run it again: K_exp is then tuned "
                "on the pilot's FRF."))
    _common(plan)
    plan.add_argument("--out", type=Path, default=Path("plan"), help="plan folder (default: plan)")
    plan.add_argument("--config", type=Path, default=None, help="configuration file")
    plan.add_argument("--seed", default=None, metavar="INT", help="master seed (default: the config's)")
    plan.add_argument("--duration", default=None, metavar="SECONDS",
                      help="identification experiment length in s (default 1200)")
    plan.add_argument("--order", default=None, help=argparse.SUPPRESS)
    plan.add_argument("--u-resolution", type=float, default=0.0, metavar="AMPERE",
                      help="resolution of the recorded u in A (0: float logging)")
    plan.add_argument("--simulate", choices=("pilot", "all"), default=None,
                      help="dry run without a target: let the digital twin play the pilot, or "
                           "every experiment (planning again as the pilot and detection records "
                           "arrive) and write the records")
    plan.add_argument("--kexp-from", type=Path, default=None, metavar="RUN_DIR",
                      help="put the loop part of RUN_DIR's designed controller (--controller, "
                           "default K9_RP) in the loop instead of K_exp: the next step of "
                           "'inferctl iterate' on a real setup (no pilot); each line of r_u is "
                           "scaled so that the plant input keeps RUN_DIR's spectrum")
    plan.add_argument("--controller", default="K9_RP", help=argparse.SUPPRESS)
    plan.add_argument("--configured-excitation", action="store_true",
                      help="with --kexp-from: the configured r_u, not scaled per line")
    _threads_option(plan)


def _cmd_plan(args: argparse.Namespace) -> int:
    from inferctl.pipeline.config import load_config
    from inferctl.pipeline.stage_plan import plan_experiments, simulate_all, simulate_plan
    from inferctl.pipeline.stages import build_twin

    cfg = load_config(args.config, overrides=_run_overrides(args))
    from inferctl.pipeline.config_sections import PlantSection

    if not PlantSection.of(cfg).is_siso:  # the MIMO graph (issue 20)
        return _plan_mimo(cfg, args)
    kexp = None
    if args.kexp_from is not None:  # the next step of an iteration (issue 21)
        from inferctl.pipeline.iterate import step_controller

        kexp = step_controller(args.kexp_from, args.controller,
                               keep_input=not args.configured_excitation)
    plan = plan_experiments(cfg, args.out, u_resolution_a=args.u_resolution, kexp=kexp)
    if args.simulate == "pilot":
        written = simulate_plan(cfg, args.out, build_twin(cfg), experiments=("pilot",))
        sys.stdout.write("".join(f"record (twin): {p}\n" for p in written))
    elif args.simulate == "all":
        plan, written = simulate_all(cfg, args.out, build_twin(cfg),
                                     u_resolution_a=args.u_resolution, kexp=kexp)
        sys.stdout.write("".join(f"record (twin): {p}\n" for p in written))
    sys.stdout.write(f"plan:    {args.out / 'manifest.json'}\n"
                     f"K_exp:   {plan.manifest['kexp']['source']}\n")
    return 0


def _plan_mimo(cfg: Any, args: argparse.Namespace) -> int:
    """``inferctl plan`` for ``[plant] channels`` other than "siso": MIMO signals and manifest."""
    from inferctl.pipeline.mimo_plan import plan_mimo_experiments, simulate_mimo_plan

    manifest = plan_mimo_experiments(cfg, args.out)
    if args.simulate is not None:  # the MIMO plan has no pilot: "pilot" and "all" run every entry
        written = simulate_mimo_plan(cfg, args.out)
        sys.stdout.write("".join(f"record (twin): {p}\n" for p in written))
    sys.stdout.write(f"plan:    {manifest}\nK_exp:   FEM model, eq. (4.19) per collocated loop\n")
    return 0


def _cmd_config(args: argparse.Namespace) -> int:
    import tomli_w

    from inferctl.pipeline.config import ConfigError, default_config_text, load_config

    if args.check is not None:
        try:
            cfg = load_config(args.check)
        except ConfigError as exc:
            for problem in exc.problems:
                sys.stderr.write(f"{args.check}: {problem}\n")
            return 3
        for w in cfg.warnings:
            sys.stderr.write(f"{args.check}: warning: {w}\n")
        sys.stdout.write(f"{args.check}: valid\n")
        return 0
    if args.config is None:
        sys.stdout.write(default_config_text())
    else:
        sys.stdout.write(tomli_w.dumps(load_config(args.config).data))
    return 0


def _cmd_twin(args: argparse.Namespace) -> int:
    from inferctl.pipeline.config import load_config
    from inferctl.pipeline.stages import build_twin, engineer_model_stage

    cfg = load_config(args.config)
    twin = build_twin(cfg)
    fem = engineer_model_stage(cfg)
    sys.stdout.write("digital twin eigenfrequencies [Hz]:\n")
    sys.stdout.write("  " + ", ".join(f"{f:.2f}" for f in twin.modes_hz() if f < 1000) + "\n")
    sys.stdout.write("engineer's FEM model eigenfrequencies [Hz]:\n")
    sys.stdout.write("  " + ", ".join(f"{f:.2f}" for f in fem.modes_hz) + "\n")
    sys.stdout.write(f"sampling: {twin.fs_hz:.0f} Hz, one-sample computational delay, ZOH\n")
    return 0


def _int_option(text: str, name: str, key: str) -> int:
    from inferctl.pipeline.config import ConfigError

    try:
        return int(text, 10)
    except ValueError as exc:
        raise ConfigError([f"{name} {text}: {key} must be an integer; fix: e.g. {name} 2010"]) from exc


def _float_option(text: str, name: str, key: str, *, allow_zero: bool = False) -> float:
    from inferctl.pipeline.config import ConfigError

    try:
        val = float(text)
    except ValueError as exc:
        raise ConfigError([f"{name} {text}: {key} must be a number; fix: e.g. {name} 1200"]) from exc
    if not math.isfinite(val) or val < 0 or (val == 0 and not allow_zero):
        raise ConfigError([f"{name} {text}: {key} must be a finite number > 0; fix: e.g. {name} 1200"])
    return val


def _run_overrides(args: argparse.Namespace) -> dict[str, Any]:
    overrides: dict[str, Any] = {}
    if args.seed is not None:
        overrides["seed"] = _int_option(args.seed, "--seed", "seed")
    if args.duration is not None:
        overrides.setdefault("experiment", {})["duration_s"] = _float_option(
            args.duration, "--duration", "experiment.duration_s")
    if args.order is not None:
        overrides.setdefault("identification", {})["order"] = (
            "auto" if args.order == "auto" else _int_option(args.order, "--order", "identification.order"))
    return overrides


def _plant_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """``[plant]`` from ``--plant`` and ``--data`` (a folder relative to the current one)."""
    from inferctl.pipeline.config import ConfigError

    if args.data is not None and args.plant == "twin":
        raise ConfigError([(f"--data {args.data}: recorded data is for --plant recorded; fix: "
                            "drop --data, or use --plant recorded")])
    over: dict[str, Any] = {}
    if args.plant is not None or args.data is not None:
        over["kind"] = args.plant or "recorded"
    if args.data is not None:
        over["data_dir"] = str(Path(args.data).resolve())
    return {"plant": over} if over else {}


def _cmd_run(args: argparse.Namespace) -> int:
    if args.stages:
        from inferctl.pipeline.graph import stage_table_text

        sys.stdout.write("stages of 'inferctl run', in order:\n" + stage_table_text() + "\n")
        return 0
    from inferctl.pipeline.config import load_config
    from inferctl.pipeline.outputs import prepare_output_dir
    from inferctl.pipeline.progress import log_line
    from inferctl.pipeline.run import run_pipeline

    if getattr(args, "t_start", None) is not None:
        log_line(f"startup: done in {time.perf_counter() - args.t_start:.1f} s")
    cap = _float_option(args.cache_max_mb, "--cache-max-mb", "the cache size cap", allow_zero=True)
    cfg = load_config(args.config, overrides={**_run_overrides(args), **_plant_overrides(args)})
    for w in cfg.warnings:
        sys.stderr.write(f"inferctl run: warning: {w}\n")
    prepare_output_dir(args.out)
    # [plant] of the config (or --plant/--data): the twin, or the records of a plan folder
    result = run_pipeline(cfg, args.out, use_cache=not args.no_cache, progress=not args.quiet,
                          until=args.until, cache_max_mb=cap)
    sys.stdout.write(f"report:  {result.report_path}\nresults: {result.results_path}\n")
    return 0


def _cmd_cache(args: argparse.Namespace) -> int:
    from inferctl.pipeline.outputs import output_lock, prepare_output_dir, read_json
    from inferctl.pipeline.store import cache_size_bytes, prune_cache

    root = Path(args.out) / "cache"
    if args.action == "info":
        n = len(list(root.glob("*.pkl"))) if root.is_dir() else 0
        sys.stdout.write(f"{root}: {n} entries, {cache_size_bytes(root) / 1e6:.1f} MB\n")
        return 0
    cap = None if args.max_mb is None else _float_option(args.max_mb, "--max-mb", "the size cap",
                                                         allow_zero=True)
    out = prepare_output_dir(args.out)
    keep: frozenset[str] = frozenset()
    if (out / "results.json").is_file():
        try:
            keep = frozenset(st["key"] for st in read_json(out / "results.json").get("stages", []))
        except (ValueError, KeyError, TypeError, AttributeError):
            keep = frozenset()
    before = cache_size_bytes(root)
    with output_lock(out):
        removed = prune_cache(root, max_bytes=None if cap is None else cap * 1e6, keep=keep)
    sys.stdout.write(f"{root}: removed {len(removed)} entries, "
                     f"{(before - cache_size_bytes(root)) / 1e6:.1f} MB freed, "
                     f"{cache_size_bytes(root) / 1e6:.1f} MB left\n")
    return 0


_HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "run": _cmd_run, "config": _cmd_config, "twin": _cmd_twin, "cache": _cmd_cache,
    "plan": _cmd_plan, "sweep": _cmd_sweep, "iterate": cmd_iterate}


def _fail(args: argparse.Namespace, exc: BaseException, code: int, text: str) -> int:
    if getattr(args, "debug", False):
        traceback.print_exception(exc)
    sys.stderr.write(f"inferctl {args.command}: {text}\n")
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``inferctl`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status, one of :data:`EXIT_CODES` (argparse exits with 2 itself on a usage error).
    """
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.version:
        sys.stdout.write(f"inferctl {__version__}\n")
        return 0
    if args.command is None:
        parser.print_help()
        return 2
    # before any BLAS library is loaded: the libraries and the sweep's workers start with it
    args.thread_policy = apply_thread_policy(getattr(args, "blas_threads", None))
    if args.command == "run" and not args.quiet and not args.stages:
        # the first progress line, before the seconds of importing the numerical stack
        from inferctl.pipeline.progress import log_line

        args.t_start = time.perf_counter()
        log_line(f"startup: loading numpy, scipy, python-control, numba ({_policy_text(args)})")
    return _dispatch(args)


def _policy_text(args: argparse.Namespace) -> str:
    policy: ThreadPolicy | None = getattr(args, "thread_policy", None)
    return policy.describe() if policy is not None else "BLAS threads: not set by inferctl"


def _dispatch(args: argparse.Namespace) -> int:
    """Run the command's handler; map every failure to one line and an exit code."""
    from inferctl.errors import InferctlError
    from inferctl.pipeline.config import ConfigError
    from inferctl.pipeline.outputs import OutputError
    from inferctl.pipeline.run import RunInterrupted

    try:
        return _HANDLERS[args.command](args)
    except ConfigError as exc:
        return _fail(args, exc, 3, f"error: {exc}")
    except OutputError as exc:
        return _fail(args, exc, 4, f"error: {exc}")
    except InferctlError as exc:
        return _fail(args, exc, 1, f"error: {exc}")
    except RunInterrupted as exc:
        return _fail(args, exc, 130, f"{exc}")
    except KeyboardInterrupt as exc:
        return _fail(args, exc, 130, "interrupted; cached stages kept")
    except BrokenPipeError:
        return 0
    except Exception as exc:  # noqa: BLE001 - the last line of defence: one line, not a traceback
        return _fail(args, exc, 70, f"internal error: {type(exc).__name__}: {exc} (a bug; rerun with "
                     "--debug for the traceback and report it)")

if __name__ == "__main__":
    raise SystemExit(main())
