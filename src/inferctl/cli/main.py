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
from inferctl.experiment.plan import load_recorded
from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import stage_names, stage_table_text
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stage_plan import plan_experiments, simulate_plan
from inferctl.pipeline.stages import build_twin, engineer_model_stage

__all__ = ["main"]

_DESCRIPTION = """\
inferctl: identification for robust inferential control (Grassens 2010) on a digital twin
of the flexible-beam setup.  The beam is driven at u = a1 = a3, measured at y = (s1+s3)/2,
and controlled for the unmeasured point z = s2.

  inferctl run          the whole method on the twin, writes report.html and results.json
  inferctl config       print the default configuration (TOML, frequencies in Hz)
  inferctl twin         print the twin's eigenfrequencies and features
  inferctl plan         write the experiments for your own setup (signals, K_exp, manifest)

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
    run.add_argument("--plant", choices=("twin", "recorded"), default="twin",
                     help="run on the digital twin (default) or on recorded data (--data)")
    run.add_argument("--data", type=Path, default=None, metavar="DIR",
                     help="with --plant recorded: the plan folder of 'inferctl plan' with the "
                          "records in DIR/records/ (checked against the plan before the run)")
    _add_plan_parser(sub)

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
    return parser


def _add_plan_parser(sub: Any) -> None:
    plan = sub.add_parser(
        "plan",
        help="write the experiments for a real setup (signals, K_exp, manifest)",
        description="Write everything the real-time target needs: the excitation r_u of the "
        "pilot, identification and validation experiments (Sec. 2.2.3, 6.2.2) as CSV and .npz, "
        "K_exp as a controller file (JSON, C header, .mat) and manifest.json (which signal goes "
        "where, sampling time, units, sign convention, the record file each experiment must "
        "come back as).  Run it once, run the pilot with K_exp_pilot, save records/pilot.npz, "
        "and run it again: K_exp is then tuned on the pilot's FRF.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    plan.add_argument("--out", type=Path, default=Path("plan"), help="plan folder (default: plan)")
    plan.add_argument("--config", type=Path, default=None, help="configuration file")
    plan.add_argument("--seed", type=int, default=None, help="master seed (default: the config's)")
    plan.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                      help="identification experiment length in s (default 1200)")
    plan.add_argument("--u-resolution", type=float, default=0.0, metavar="AMPERE",
                      help="resolution of the recorded u in A (0: float logging)")
    plan.add_argument("--simulate", choices=("pilot", "all"), default=None,
                      help="dry run without a target: let the digital twin play the pilot (or "
                           "every experiment whose controller exists) and write the records")


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    overrides: dict[str, Any] = {}
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.duration is not None:
        overrides.setdefault("experiment", {})["duration_s"] = args.duration
    return overrides


def _cmd_plan(args: argparse.Namespace) -> int:
    cfg = load_config(args.config, overrides=_overrides(args))
    plan = plan_experiments(cfg, args.out, u_resolution_a=args.u_resolution)
    if args.simulate is not None:
        names = ("pilot",) if args.simulate == "pilot" else None
        written = simulate_plan(cfg, args.out, build_twin(cfg), experiments=names)
        sys.stdout.write("".join(f"record (twin): {p}\n" for p in written))
    sys.stdout.write(f"plan:    {args.out / 'manifest.json'}\nK_exp:   {plan.manifest['kexp']['source']}\n")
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
    plant = None
    if args.plant == "recorded":
        if args.data is None:
            raise DataError("--plant recorded needs --data DIR, the plan folder with the records")
        plant = load_recorded(args.data)
    result = run_pipeline(cfg, args.out, use_cache=not args.no_cache, progress=not args.quiet,
                          until=args.until, plant=plant)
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
    handlers = {"run": _cmd_run, "config": _cmd_config, "twin": _cmd_twin, "plan": _cmd_plan}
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
