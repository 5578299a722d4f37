"""``inferctl iterate``: the iteration of identification and control (issue 21, docs/iterate.md)."""

# ruff: noqa: PLC0415  (the numerical stack is imported when the command runs, as in cli.main)

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["add_iterate_parser", "cmd_iterate"]

_DESCRIPTION = (
    "Iterate experiment, identification, validation and design (thesis Sec. 4.1): step k runs "
    "the identification and validation experiments with K^(k-1) in the loop (its e_y part K2; "
    "r_z = 0), identifies with it (eq. 4.4), validates and designs K^k.  Step 0 is 'inferctl "
    "run'.  A candidate goes in the loop only if it stabilizes the identified model and its "
    "J_WC on the validated set is finite; the controller returned never has a larger J_WC than "
    "an earlier one.  Writes OUT/step_k/ (normal run folders), OUT/iteration.json and "
    "OUT/iteration.html.  With --from-folders it only reads OUT/step_k/ (steps recorded on a "
    "real setup: 'inferctl plan --kexp-from OUT/step_k', record, 'inferctl run --data PLAN "
    "--out OUT/step_(k+1)') and says what to run next.")


def add_iterate_parser(sub: Any, common: Callable[[argparse.ArgumentParser], None],
                       extra: dict[str, Any]) -> None:
    """Add the ``iterate`` subcommand.

    Parameters
    ----------
    sub : argparse subparsers
        The subcommands of ``inferctl``.
    common : callable
        Adds the options every command has.
    extra : dict
        Keyword arguments of ``add_parser`` (formatter, epilog).
    """
    it = sub.add_parser("iterate", help="iterate identification and control on the twin",
                        description=_DESCRIPTION, **extra)
    common(it)
    it.add_argument("--out", type=Path, default=Path("out-iterate"),
                    help="output folder (default: ./out-iterate)")
    it.add_argument("--config", type=Path, default=None, help="configuration file of every step")
    it.add_argument("--max-steps", type=int, default=4, metavar="N",
                    help="at most N steps, step 0 included (default 4)")
    it.add_argument("--rel-tol", type=float, default=0.005, metavar="TOL",
                    help="stop when J_WC and J on the model change by less than TOL (default 0.005)")
    it.add_argument("--controller", default="K9_RP",
                    help="the designed controller put in the loop (default K9_RP)")
    it.add_argument("--configured-excitation", action="store_true",
                    help="run every step with the configured r_u; by default each line of r_u is "
                         "scaled so that the plant input keeps step 0's spectrum (a tight loop "
                         "would otherwise starve the low band)")
    it.add_argument("--from-folders", action="store_true",
                    help="only read OUT/step_k/ (recorded steps) and write iteration.json")
    it.add_argument("--no-cache", action="store_true", help="recompute every stage")
    it.add_argument("--quiet", action="store_true", help="no progress output")


def cmd_iterate(args: argparse.Namespace) -> int:
    """Run ``inferctl iterate``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        0.
    """
    from inferctl.pipeline.config import load_config
    from inferctl.pipeline.iterate import IterateOptions, iterate, iteration_from_folders

    opts = IterateOptions(max_steps=args.max_steps, rel_tol=args.rel_tol, controller=args.controller,
                          keep_input=not args.configured_excitation)
    if args.from_folders:
        res = iteration_from_folders(args.out, options=opts)
    else:
        def log(msg: str) -> None:
            if not args.quiet:
                sys.stderr.write(f"iterate: {msg}\n")
        res = iterate(load_config(args.config), args.out, options=opts, use_cache=not args.no_cache,
                      progress=not args.quiet, log=log)
    for r in res.records:
        ratio = "-" if r.ratio_best is None else f"{r.ratio_best:.4f}"
        sys.stdout.write(f"step {r.step}: J {r.J_model:.5g}  J_WC {r.J_wc:.5g}  "
                         f"J(truth)/best {ratio}  ({r.total_s:.0f} s)\n")
    sys.stdout.write(f"stop:    {res.stop_reason}\nbest:    step {res.best_step}\n"
                     f"record:  {res.out_dir / 'iteration.json'}\n")
    return 0
