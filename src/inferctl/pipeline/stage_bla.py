"""Stage ``bla``: best linear approximation with noise and distortion variances (issue 10, item 5).

Runs ``N_REALIZATIONS`` random-phase multisines (the identification lines and amplitudes, new
phases) with ``K_exp`` for the identification experiment's length each, and estimates the BLA
with its two variances (:mod:`inferctl.experiment.bla`, Pintelon and Schoukens' robust method,
as in FdiTools).  The report shows ``|G_bla|`` with the noise std and the noise-plus-distortion
std (the figure FdiTools users know); on the twin the FRF error against the exact FRF is
reported in std of each.  Not in :data:`~inferctl.pipeline.graph.STAGES` yet: add ``BLA``
after ``EXPERIMENT`` to run it (it costs ``N_REALIZATIONS`` identification experiments).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.experiment.bla import (
    BestLinearApproximation,
    bla_from_experiments,
    random_phase_realizations,
    run_bla_experiments,
)
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import seed_for
from inferctl.report.document import Section, Table
from inferctl.report.plots import lines

__all__ = ["BAND_HZ", "BLA", "N_REALIZATIONS", "bla_results", "bla_section", "compute_bla"]

#: Phase realizations of the BLA experiment.
N_REALIZATIONS = 8
#: Frequency bands (Hz) of the summary: below the bracket, the bracket.
BAND_HZ = {"below_100": (0.0, 100.0), "bracket_170_190": (170.0, 190.0)}


def compute_bla(inp: StageInputs) -> tuple[BestLinearApproximation, Any]:
    """Run the realizations on the run's plant and estimate the BLA.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``; reads ``[experiment]`` and the seed.

    Returns
    -------
    tuple
        The BLA and the plant's exact FRF on its grid (``None`` without the twin).
    """
    p, exp, kx = inp.up["plant"], inp.up["experiment"], inp.up["kexp"].kexp
    plant = p.plant
    n_tr = int(inp.cfg.section("experiment")["n_transient_periods"])
    seeds = [int(s) for s in
             np.random.SeedSequence(seed_for(inp.cfg, "bla_phases")).generate_state(N_REALIZATIONS)]
    res = run_bla_experiments(plant, kx.K_discrete, random_phase_realizations(exp.multisine, seeds),
                              n_periods=int(exp.n_periods), n_transient=n_tr,
                              seed=seed_for(inp.cfg, "bla_noise"))
    bla = bla_from_experiments(res)
    truth = None if p.truth is None else p.truth(bla.plant.omega_rad_s)
    return bla, truth


def bla_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``bla`` (variance ratios per band, FRF error in std) and ``fig_bla``.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``out["bla"]``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    b, truth = out["bla"]
    f = b.plant.freqs_hz
    ratio = b.var_total / b.var_noise
    summary: dict[str, Any] = {"n_realizations": b.n_realizations, "n_periods": b.n_periods}
    for name, (lo, hi) in BAND_HZ.items():
        s = (f >= lo) & (f <= hi)
        summary[f"ratio_total_over_noise_{name}"] = {
            "z": float(np.median(ratio[s, 0])), "y": float(np.median(ratio[s, 1]))}
    if truth is not None:
        br = (f >= 130) & (f <= 190)
        err = np.abs(b.realizations[0] - truth.data[:, :, 0])[br]
        summary["max_error_over_noise_std_130_190"] = float(
            np.max(err / np.sqrt(b.n_realizations * b.var_noise[br])))
        summary["max_error_over_total_std_130_190"] = float(np.max(err / b.std_single[br]))
    fig = {"freqs_hz": f, "Gz": b.plant.data[:, 0, 0], "Gy": b.plant.data[:, 1, 0],
           "std_noise_z": np.sqrt(b.var_noise[:, 0]), "std_noise_y": np.sqrt(b.var_noise[:, 1]),
           "std_total_z": np.sqrt(b.var_total[:, 0]), "std_total_y": np.sqrt(b.var_total[:, 1])}
    return {"bla": summary, "figures": {"fig_bla": fig}}


def bla_section(r: Mapping[str, Any]) -> Section:
    """Render the BLA with its noise and distortion std (the FdiTools figure).

    Parameters
    ----------
    r : Mapping
        Results with ``bla`` and ``figures.fig_bla``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Best linear approximation: noise and nonlinear distortions")
    d, b = r["figures"]["fig_bla"], r["bla"]
    f = d["freqs_hz"]
    for out in ("y", "z"):
        s.figure(f"BLA {out}", f"|G{out}| (BLA over {b['n_realizations']} random-phase "
                 "realizations), the std of the noise, and of noise plus nonlinear distortions.",
                 lines([(f"|G{out}| BLA", f, np.abs(d[f"G{out}"]), "-"),
                        ("std noise", f, d[f"std_noise_{out}"], ":"),
                        ("std noise + distortion", f, d[f"std_total_{out}"], "--")],
                       xlabel="frequency [Hz]", ylabel="magnitude", logx=True, logy=True))
    rows = tuple((band, f"{v['z']:.3g}", f"{v['y']:.3g}") for band, v in
                 ((k.removeprefix("ratio_total_over_noise_"), b[k]) for k in b
                  if k.startswith("ratio_total_over_noise_")))
    s.table(Table("Median of (noise + distortion) / noise variance", ("band", "z", "y"), rows))
    if "max_error_over_total_std_130_190" in b:
        s.text(f"Largest error of the single-realization FRF against the twin's exact FRF in "
               f"130-190 Hz: {b['max_error_over_noise_std_130_190']:.3g} noise std, "
               f"{b['max_error_over_total_std_130_190']:.3g} (noise + distortion) std.")
    return s


BLA = Stage(
    name="bla", version="1", label="best linear approximation", thesis="(not in the thesis)",
    what=f"{N_REALIZATIONS} random-phase realizations of the identification multisine: the BLA "
         "with the noise variance and the noise-plus-nonlinear-distortion variance",
    needs=("plant", "kexp", "experiment"), config=("seed", "experiment", "twin"),
    compute=compute_bla, results=bla_results, report=bla_section,
)
