"""Command-line interface: ``inferctl run | config | twin``.

Frequencies on the command line and in the configuration are in Hz.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import tomli_w

from inferctl._version import __version__
from inferctl.errors import DataError, InferctlError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import stage_names, stage_table_text
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stages import build_twin, engineer_model_stage
from inferctl.pipeline.sweep import SweepOptions, run_sweep
from inferctl.pipeline.sweep_spec import load_sweep

__all__ = ["main"]

_DESCRIPTION = """\
inferctl: identification for robust inferential control (Grassens 2010) on a digital twin
of the flexible-beam setup.  The beam is driven at u = a1 = a3, measured at y = (s1+s3)/2,
and controlled for the unmeasured point z = s2.

  inferctl run          the whole method on the twin, writes report.html and results.json
  inferctl config       print the default configuration (TOML, frequencies in Hz)
  inferctl twin         print the twin's eigenfrequencies and features
  inferctl sweep        run variants of the configuration in parallel (Dask), with a summary

Run 'inferctl <command> --help' for the options of each command.
"""

_RUN_HELP = f"""\
Run the method end to end on the digital twin (thesis Ch. 2-5), stage by stage:

{stage_table_text()}

Stage results are cached in OUT/cache keyed by their inputs, so a changed weight recomputes
only what depends on it ('--stages' lists the graph, '--until STAGE' stops after a stage).
Writes OUT/report.html (self-contained), OUT/results.json and OUT/controllers/.
"""


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="inferctl",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="run the whole method on the twin and write the report",
        description=_RUN_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("--out", type=Path, default=Path("out"),
                     help="output folder for report.html, results.json and the cache (default: out)")
    run.add_argument("--config", type=Path, default=None,
                     help="TOML file merged over the defaults (see 'inferctl config')")
    run.add_argument("--seed", type=int, default=None,
                     help="master seed (default: the config's, 2010); same seed, same results")
    run.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                     help="identification experiment length in s (default 1200, as in the thesis)")
    run.add_argument("--order", default=None,
                     help="identified model order, an integer (the thesis used 9) or 'auto' "
                          "(default: chosen by the order scan over identification.order_range)")
    run.add_argument("--no-cache", action="store_true", help="recompute every stage")
    run.add_argument("--until", choices=stage_names(), default=None, metavar="STAGE",
                     help="stop after this stage; results and report hold the stages run "
                          f"(one of: {', '.join(stage_names())})")
    run.add_argument("--stages", action="store_true",
                     help="list the stages (name, thesis reference, what each needs) and exit")
    run.add_argument("--quiet", action="store_true", help="no progress bars")

    cfg = sub.add_parser(
        "config",
        help="print the default configuration",
        description="Print the default configuration as TOML (frequencies in Hz, times in s). "
        "Save it, edit it, and pass it with 'inferctl run --config FILE'.",
    )
    cfg.add_argument("--config", type=Path, default=None,
                     help="print this file merged over the defaults instead")

    twin = sub.add_parser(
        "twin",
        help="print the digital twin's modes and features",
        description="Print the eigenfrequencies (Hz) of the digital twin and of the engineer's "
        "FEM model, and the twin's main parameters.",
    )
    twin.add_argument("--config", type=Path, default=None, help="configuration file")
    _add_sweep_parser(sub)
    return parser


def _add_sweep_parser(sub: Any) -> None:
    sw = sub.add_parser(
        "sweep",
        help="run variants of the configuration in parallel on Dask",
        description="Run every variant of a sweep TOML (a product of [[sweep.axis]] values and "
        "seeds, or a list of [[sweep.variant]]; format in docs/SWEEP.md) as the normal pipeline, "
        "each in OUT/variants/NAME with its own cache, on a Dask cluster. Failures are recorded "
        "per variant; finished variants are skipped on a second run. Writes OUT/summary.csv, "
        "OUT/summary.parquet and OUT/sweep.html.",
    )
    sw.add_argument("sweep_file", type=Path, help="the sweep TOML")
    sw.add_argument("--out", type=Path, default=Path("out-sweep"), help="output folder")
    sw.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="address of an existing Dask scheduler (default: a local cluster)")
    sw.add_argument("--workers", type=int, default=2, help="workers of the local cluster")
    sw.add_argument("--no-resume", action="store_true", help="rerun finished variants")
    sw.add_argument("--retry-failed", action="store_true", help="rerun variants that failed")
    sw.add_argument("--until", choices=stage_names(), default=None, metavar="STAGE",
                    help="last stage of every variant")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")


def _cmd_sweep(args: argparse.Namespace) -> int:
    spec = load_sweep(args.sweep_file)
    res = run_sweep(spec, args.out, SweepOptions(
        scheduler=args.scheduler, n_workers=args.workers, resume=not args.no_resume,
        retry_failed=args.retry_failed, until=args.until, progress=not args.quiet))
    n_bad = sum(r.get("status") != "ok" for r in res.rows)
    sys.stdout.write(f"variants: {len(res.rows)} ({len(res.skipped)} skipped as finished, "
                     f"{n_bad} failed)\nsummary: {res.csv_path}\n         {res.parquet_path}\n"
                     f"report:  {res.report_path}\n")
    return 0


def _cmd_config(args: argparse.Namespace) -> int:
    sys.stdout.write(tomli_w.dumps(load_config(args.config).data))
    return 0


def _cmd_twin(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    twin = build_twin(cfg)
    fem = engineer_model_stage(cfg)
    sys.stdout.write("digital twin eigenfrequencies [Hz]:\n")
    sys.stdout.write("  " + ", ".join(f"{f:.2f}" for f in twin.modes_hz() if f < 1000) + "\n")
    sys.stdout.write("engineer's FEM model eigenfrequencies [Hz]:\n")
    sys.stdout.write("  " + ", ".join(f"{f:.2f}" for f in fem.modes_hz) + "\n")
    sys.stdout.write(f"sampling: {twin.fs_hz:.0f} Hz, one-sample computational delay, ZOH\n")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    if args.stages:
        sys.stdout.write("stages of 'inferctl run', in order:\n" + stage_table_text() + "\n")
        return 0
    overrides: dict[str, Any] = {}
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.duration is not None:
        overrides.setdefault("experiment", {})["duration_s"] = args.duration
    if args.order is not None:
        overrides.setdefault("identification", {})["order"] = (
            args.order if args.order == "auto" else _int_arg(args.order, "--order"))
    cfg = load_config(args.config, overrides=overrides)
    result = run_pipeline(cfg, args.out, use_cache=not args.no_cache, progress=not args.quiet,
                          until=args.until)
    sys.stdout.write(f"report:  {result.report_path}\nresults: {result.results_path}\n")
    return 0


def _int_arg(text: str, name: str) -> int:
    try:
        return int(text)
    except ValueError as exc:
        raise DataError(f"{name} must be an integer or 'auto', got {text!r}") from exc


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``inferctl`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 1 on a reported error, 2 without a command.
    """
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.version:
        sys.stdout.write(f"inferctl {__version__}\n")
        return 0
    handlers = {"run": _cmd_run, "config": _cmd_config, "twin": _cmd_twin, "sweep": _cmd_sweep}
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return handlers[args.command](args)
    except InferctlError as exc:
        sys.stderr.write(f"inferctl {args.command}: error: {exc}\n")
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
