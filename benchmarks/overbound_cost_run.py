"""What the parametric overbounds cost a finished run: ``J_WC(|W|) / J_WC(gamma)`` (issue 16, item 2).

Usage: ``python benchmarks/overbound_cost_run.py OUT [OUT ...]`` (folders of ``inferctl run``, or
of the variants of a sweep: ``OUT/variants/*``).  For each run, the cached stage results of that
run (the keys in its ``results.json``) give the identified model, ``K_exp``, the weights, the
validation result and the robust designs; :func:`inferctl.robust.overbound_cost.overbound_cost`
evaluates ``J_WC(P9, K)`` on the validation lines (the envelope grid, every data set) with the
uncertainty rows scaled by ``|W_u|, |W_z|`` and by the consistent ``gamma_u, gamma_z`` themselves
(the tightest set the data allow).  Prints one Markdown row per run and controller.
"""

from __future__ import annotations

import json
import pickle
import sys
from pathlib import Path
from typing import Any

import numpy as np

from inferctl.design.problems import shaped_controller
from inferctl.pipeline.config import load_config
from inferctl.pipeline.config_sections import WeightsSection
from inferctl.pipeline.stage_experiment import weights_stage
from inferctl.robust.overbound_cost import overbound_cost

NAMES = ("K9_RP", "K4_RP", "K9_NP")


def _stage(out: Path, results: dict[str, Any], name: str) -> Any:
    key = next(s["key"] for s in results["stages"] if s["name"] == name)
    with (out / "cache" / f"{key}.pkl").open("rb") as fh:
        return pickle.load(fh)  # the run's own cache


def cost_rows(out: Path) -> list[str]:
    """Markdown rows ``| run | controller | J_WC(W) | J_WC(gamma) | ratio |`` of one run."""
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    kx = _stage(out, results, "kexp").kexp
    # the weights stage is not cached (cheap): recomputed from the run's configuration and FRF
    plant = _stage(out, results, "experiment").frf.plant
    cfg = load_config(overrides=results["config"])
    w = weights_stage(WeightsSection.of(cfg), plant["y", "u"], plant)
    G = _stage(out, results, "identification").model
    val = _stage(out, results, "validation").result
    rd = _stage(out, results, "robust").synthesis.design
    env = val.envelope
    gu, gz = env.selected(val.bound)
    ok = np.isfinite(gu) & np.isfinite(gz)
    om = 2 * np.pi * np.asarray(env.freqs_hz)[ok]
    ks_exp = shaped_controller(kx.K_discrete, w)
    rows = []
    for name in NAMES:
        K = rd.shaped.get(name)
        if K is None:
            continue
        c = overbound_cost(G, ks_exp, w, K, om, val.overbound_u.weight, val.overbound_z.weight,
                           np.asarray(gu)[ok], np.asarray(gz)[ok])
        rows.append(f"| {out.name} | {name} | {c.parametric.value:.4g} | "
                    f"{c.frequency_wise.value:.4g} | {c.ratio:.4f} |")
    return rows


def main(argv: list[str]) -> int:
    """Print the table for the given run folders."""
    if not argv:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    print("| run | controller | J_WC(P9), overbound W | J_WC(P9), gamma itself | ratio |")
    print("|---|---|---|---|---|")
    for a in argv:
        for row in cost_rows(Path(a)):
            print(row, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
