"""Stage ``bla``: nonlinear-distortion detection before the identification experiment (issue 10, 12).

Runs ``[experiment] n_realizations`` random-phase multisines (the identification lines and
amplitudes, new phases) with ``K_exp`` for ``detection_duration_s`` in total and estimates the
BLA with its two variances (:mod:`inferctl.experiment.bla`, Pintelon and Schoukens' robust
method, as in FdiTools).  From them :func:`~inferctl.experiment.shaping.distortion_ratio`
predicts, per line, the ``(noise + distortion) / noise`` variance ratio of the identification
FRF, and :func:`~inferctl.experiment.shaping.shape_multisine` lowers the lines above
``distortion_ratio_max``: the identification experiment (stage ``experiment``) runs with that
shaped signal.  The report shows ``|G_bla|`` with the noise std and the noise-plus-distortion
std (the figure FdiTools users know); on the twin the FRF error against the exact FRF is
reported in std of each.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from inferctl.design.loop_controller import InLoopController
from inferctl.errors import DataError
from inferctl.experiment.bla import BestLinearApproximation
from inferctl.experiment.protocol import Plant
from inferctl.experiment.schedule import run_group
from inferctl.experiment.shaping import AmplitudeShaping, ShapedMultisine, distortion_ratio, shape_multisine
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import ExperimentSection
from inferctl.pipeline.progress import fraction_progress
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import experiment_schedule_of
from inferctl.report.document import Section, Table
from inferctl.report.plots import lines

__all__: list[str] = []

#: Frequency bands (Hz) of the summary: below the bracket, the bracket.
BAND_HZ = {"below_100": (0.0, 100.0), "bracket_170_190": (170.0, 190.0)}


@dataclass(frozen=True, eq=False)
class DetectionStage:
    """Result of the detection stage.

    Attributes
    ----------
    bla : BestLinearApproximation or None
        The detection BLA (``None`` when ``detection_duration_s = 0``).
    shaped : ShapedMultisine or None
        The identification excitation with the distorted lines lowered (``None`` without
        detection).
    truth : FrequencyResponse or None
        The twin's exact FRF on the grid (``None`` without a twin or without detection).
    ratio_max : float
        The threshold used (0: shaping off).
    """

    bla: BestLinearApproximation | None
    shaped: ShapedMultisine | None
    truth: FrequencyResponse | None
    ratio_max: float

    @property
    def excitation(self) -> ShapedMultisine | None:
        """The excitation of the identification experiment: the shaped one, or ``None``.

        ``None`` (the configured multisine) without detection or with the shaping off
        (``ratio_max = 0``).
        """
        return self.shaped if self.ratio_max > 0 else None


def detect_and_shape(cfg: RunConfig, plant: Plant, kexp: InLoopController, *,
                     truth: Callable[[Any], FrequencyResponse] | None = None,
                     progress: Any = None) -> DetectionStage:
    """Run the detection realizations on ``plant`` and shape the identification signal.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]`` and the seed.
    plant : Plant
        The twin, a recorded plant or a driver.
    kexp : ExperimentalController or LoopController
        The controller in the loop.
    truth : callable, optional
        The exact FRF ``truth(omega_rad_s)`` (the twin's), for the report.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    DetectionStage
        The BLA, the shaped multisine and the exact FRF (``None`` parts without detection).
    """
    ex = ExperimentSection.of(cfg)
    rmax = float(ex.distortion_ratio_max)
    sched = experiment_schedule_of(cfg, plant.ts_s, kexp)
    entries = sched.group("detection")
    if not entries:
        return DetectionStage(None, None, None, rmax)
    n_tr = entries[0].n_transient
    n_id = sched.group("identification")[0].n_periods
    base = entries[0].base
    meas = run_group(plant, kexp.K_discrete, entries, progress=progress)
    bla = meas.bla
    if bla is None:  # pragma: no cover - n_real >= 2 here
        raise DataError("the detection needs experiment.n_realizations >= 2")
    ratio = distortion_ratio(bla, n_periods=max(n_id - n_tr, 1))
    shaped = shape_multisine(base, ratio, AmplitudeShaping(rmax, float(ex.min_amplitude_scale)))
    return DetectionStage(bla, shaped, None if truth is None else truth(bla.plant.omega_rad_s),
                          rmax)


def compute_bla(inp: StageInputs) -> DetectionStage:
    """Run the detection on the run's plant (stage ``bla``).

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``; reads ``[experiment]`` and the seed.

    Returns
    -------
    DetectionStage
        See :func:`detect_and_shape`.
    """
    p = inp.get(keys.PLANT)
    return detect_and_shape(inp.cfg, p.plant, inp.get(keys.KEXP).kexp,
                            truth=None if p.truth is None else p.truth.frf,
                            progress=fraction_progress(inp.progress))


def bla_summary(b: BestLinearApproximation, truth: FrequencyResponse | None, *,
                n_single: int | None = None) -> dict[str, Any]:
    """Variance ratios per band and, with the truth, the FRF error in std (``results.json``).

    Parameters
    ----------
    b : BestLinearApproximation
        The BLA.
    truth : FrequencyResponse or None
        The exact FRF on its grid.
    n_single : int, optional
        Steady-state periods of the thesis's single-realization experiment: the ratio is also
        given for an FRF of that many periods, ``1 + n_single max(r - 1, 0) / P`` (the distortion
        does not average over periods, the noise does).

    Returns
    -------
    dict
        ``n_realizations``, ``n_periods``, ``ratio_total_over_noise`` (``{band: {"z", "y"}}``,
        median per output), ``ratio_single_experiment`` (``{band: {"z", "y", "n_periods"}}``,
        with ``n_single``) and
        ``max_error_over_{noise,total}_std_130_190`` (single realization, twin only).
    """
    f = b.plant.freqs_hz
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = b.var_total / b.var_noise
    total: dict[str, Any] = {}
    single_exp: dict[str, Any] = {}
    for name, (lo, hi) in BAND_HZ.items():
        s = (f >= lo) & (f <= hi)
        total[name] = {"z": float(np.median(ratio[s, 0])), "y": float(np.median(ratio[s, 1]))}
        if n_single is not None:
            single = 1.0 + np.maximum(ratio[s] - 1.0, 0.0) * (n_single / b.n_periods)
            single_exp[name] = {"z": float(np.median(single[:, 0])), "y": float(np.median(single[:, 1])),
                                "n_periods": int(n_single)}
    summary: dict[str, Any] = {"n_realizations": b.n_realizations, "n_periods": b.n_periods,
                               "ratio_total_over_noise": total}
    if n_single is not None:
        summary["ratio_single_experiment"] = single_exp
    if truth is not None:
        br = (f >= 130) & (f <= 190)
        err = np.abs(b.realizations[0] - truth.data[:, :, 0])[br]
        summary["max_error_over_noise_std_130_190"] = float(
            np.max(err / np.sqrt(b.n_realizations * b.var_noise[br])))
        summary["max_error_over_total_std_130_190"] = float(np.max(err / b.std_single[br]))
    return summary


#: Two-sided level of the band the noise+distortion std of a linear line falls in (figure).
SCATTER_BAND_LEVEL = 0.99


def scatter_band(n_realizations: int, level: float = SCATTER_BAND_LEVEL) -> tuple[float, float]:
    """Return the band of ``std_total / std_noise`` on a line without distortion.

    ``var_total`` is the sample variance of ``M`` realizations: for a linear line
    ``2 (M - 1) var_total / var_noise`` is ``chi2(2 (M - 1))`` (``var_noise`` has many more
    degrees of freedom, docs/noise.md), so the noise+distortion std lies in
    ``std_noise sqrt(q / (2 (M - 1)))`` for the ``(1 -+ level) / 2`` quantiles ``q``.

    Parameters
    ----------
    n_realizations : int
        ``M >= 2``.
    level : float
        Two-sided probability of the band.

    Returns
    -------
    tuple of float
        ``(lower, upper)`` factors on ``std_noise``.
    """
    dof = 2 * (int(n_realizations) - 1)
    lo, hi = stats.chi2.ppf([(1 - level) / 2, (1 + level) / 2], dof) / dof
    return float(np.sqrt(lo)), float(np.sqrt(hi))


def noise_consistency(b: BestLinearApproximation) -> dict[str, Any]:
    """Check ``std(noise) <= std(noise + distortion)`` up to the total's own scatter, per line.

    Parameters
    ----------
    b : BestLinearApproximation
        The BLA.

    Returns
    -------
    dict
        Per output ``z, y``: ``frac_below_band`` (lines whose ``std_total / std_noise`` is below
        the lower edge of :func:`scatter_band`; ``(1 - level) / 2`` expected), ``min_ratio`` and
        where, and ``simultaneous_lower`` (the lower edge at level ``1 - 0.001 / n_lines``: every
        line above it means no line contradicts the noise estimate at the 0.1 % level).
    """
    lo, _ = scatter_band(b.n_realizations)
    n = b.var_noise.size
    sim_lo, _ = scatter_band(b.n_realizations, 1 - 2 * 0.001 / n)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.sqrt(b.var_total / b.var_noise)
    f = b.plant.freqs_hz
    out: dict[str, Any] = {"band_level": SCATTER_BAND_LEVEL, "band_lower": lo,
                           "simultaneous_lower": sim_lo}
    for k, name in enumerate(("z", "y")):
        i = int(np.nanargmin(r[:, k]))
        out[name] = {"frac_below_band": float(np.mean(r[:, k] < lo)),
                     "min_ratio": float(r[i, k]), "min_ratio_hz": float(f[i]),
                     "all_above_simultaneous": bool(np.all(r[:, k] >= sim_lo))}
    return out


def _bla_figure(b: BestLinearApproximation) -> dict[str, Any]:
    lo, _ = scatter_band(b.n_realizations)
    sn_z, sn_y = np.sqrt(b.var_noise[:, 0]), np.sqrt(b.var_noise[:, 1])
    return {"freqs_hz": b.plant.freqs_hz, "Gz": b.plant.data[:, 0, 0], "Gy": b.plant.data[:, 1, 0],
            "std_noise_z": sn_z, "std_noise_y": sn_y,
            "std_total_z": np.sqrt(b.var_total[:, 0]), "std_total_y": np.sqrt(b.var_total[:, 1]),
            "band_lower_z": lo * sn_z, "band_lower_y": lo * sn_y}


def bla_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``bla`` (variance ratios, FRF error in std, shaping) and ``fig_bla``.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[experiment]`` (the single-experiment period count of the ratio).
    out : Mapping
        Stage results; reads ``keys.BLA.of(out)``.

    Returns
    -------
    dict
        Top-level results sections (``{"bla": {"detected": false}}`` without detection).
    """
    d: DetectionStage = keys.BLA.of(out)
    if d.bla is None or d.shaped is None:
        return {"bla": {"detected": False}}
    sh = d.shaped
    f = d.bla.plant.freqs_hz
    low = sh.scale < 1.0
    ex = ExperimentSection.of(cfg)
    n_single = round(ex.duration_s / ex.period_s) - int(ex.n_transient_periods)
    summary = {"detected": True, **bla_summary(d.bla, d.truth, n_single=n_single),
               "noise_consistency": noise_consistency(d.bla), "shaping": {
        "ratio_max": d.ratio_max, "n_lines_shaped": sh.n_shaped,
        "min_scale": float(sh.scale.min(initial=1.0)),
        "shaped_freqs_hz": f[low], "max_predicted_ratio": float(np.max(sh.ratio, initial=1.0))}}
    figs = {"fig_bla": _bla_figure(d.bla),
            "fig_shaping": {"freqs_hz": f, "predicted_ratio": sh.ratio, "scale": sh.scale}}
    return {"bla": summary, "figures": figs}


def bla_section(r: Mapping[str, Any]) -> Section:
    """Render the detection BLA with its noise and distortion std (the FdiTools figure).

    Parameters
    ----------
    r : Mapping
        Results with ``bla`` and ``figures.fig_bla`` / ``fig_shaping``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Nonlinear distortions: detection and shaped excitation")
    b = r["bla"]
    if not b.get("detected"):
        s.text("No detection experiment (experiment.detection_duration_s = 0 or "
               "experiment.n_realizations = 1): the identification signal is not shaped.")
        return s
    d = r["figures"]["fig_bla"]
    f = d["freqs_hz"]
    s.text(f"Detection: {b['n_realizations']} random-phase realizations of the identification "
           f"multisine, {b['n_periods']} steady-state periods each (Pintelon and Schoukens' "
           "robust BLA).  Where the noise-plus-distortion std is above the noise std, the plant "
           "does not behave linearly at this excitation level.")
    for out in ("y", "z"):
        s.figure(f"BLA {out}", f"|G{out}| (BLA over {b['n_realizations']} random-phase "
                 "realizations), the std of the noise, and of noise plus nonlinear distortions.",
                 lines([(f"|G{out}| BLA", f, np.abs(d[f"G{out}"]), "-"),
                        ("std noise", f, d[f"std_noise_{out}"], ":"),
                        ("std noise + distortion", f, d[f"std_total_{out}"], "--"),
                        *((("lower 99 % edge of std noise + distortion, linear line", f,
                            d[f"band_lower_{out}"], "-."),) if f"band_lower_{out}" in d else ())],
                       xlabel="frequency [Hz]", ylabel="magnitude", logx=True, logy=True))
    nc = b.get("noise_consistency")
    if nc:
        s.text("The noise std is estimated from the non-excited bins of each realization's record "
               "(docs/noise.md); the noise + distortion std from the scatter over the "
               f"realizations, whose own scatter puts it above {nc['band_lower']:.2f} x the noise "
               f"std on a linear line with probability {(1 + nc['band_level']) / 2:.3g}.  Lines "
               f"below that edge: z {100 * nc['z']['frac_below_band']:.2g} %, y "
               f"{100 * nc['y']['frac_below_band']:.2g} % ({50 * (1 - nc['band_level']):.2g} % "
               f"expected); smallest ratio z {nc['z']['min_ratio']:.2f} at "
               f"{nc['z']['min_ratio_hz']:.4g} Hz, y {nc['y']['min_ratio']:.2f} at "
               f"{nc['y']['min_ratio_hz']:.4g} Hz (simultaneous 0.1 % edge over all lines: "
               f"{nc['simultaneous_lower']:.2f}).")
    rows = tuple((band, f"{v['z']:.3g}", f"{v['y']:.3g}",
                  *((f"{w['z']:.3g}", f"{w['y']:.3g}") if w else ("-", "-")))
                 for band, v, w in ((band, v, b.get("ratio_single_experiment", {}).get(band))
                                    for band, v in b["ratio_total_over_noise"].items()))
    s.table(Table("Median of (noise + distortion) / noise variance: of the detection BLA, and "
                  "predicted for the thesis's single-realization experiment",
                  ("band", "z (BLA)", "y (BLA)", "z (single)", "y (single)"), rows))
    if "max_error_over_total_std_130_190" in b:
        s.text(f"Largest error of a single-realization FRF against the twin's exact FRF in "
               f"130-190 Hz: {b['max_error_over_noise_std_130_190']:.3g} noise std, "
               f"{b['max_error_over_total_std_130_190']:.3g} (noise + distortion) std.")
    sh, fs = b["shaping"], r["figures"]["fig_shaping"]
    if sh["ratio_max"] > 0:
        s.figure("Shaping", "Predicted (noise + distortion) / noise variance ratio of the "
                 "identification FRF per line, and the amplitude factor of each line: lines above "
                 f"{sh['ratio_max']:g} are lowered by sqrt({sh['ratio_max']:g} / ratio).",
                 lines([("predicted ratio", fs["freqs_hz"], fs["predicted_ratio"], "-"),
                        ("amplitude factor", fs["freqs_hz"], fs["scale"], "--")],
                       xlabel="frequency [Hz]", ylabel="ratio / factor", logx=True, logy=True))
        s.text(f"{sh['n_lines_shaped']} lines lowered (smallest factor {sh['min_scale']:.3g}); "
               f"largest predicted ratio before shaping {sh['max_predicted_ratio']:.3g}.")
    return s


BLA = Stage(
    name="bla", version="2", label="nonlinear-distortion detection",
    thesis="(not in the thesis; Pintelon and Schoukens 2012, Sec. 3.4)",
    what="random-phase realizations of the identification multisine: the BLA with the noise and "
         "the noise-plus-distortion variance; distorted lines lowered in the identification signal",
    needs=("plant", "kexp"), config=("seed", "experiment", "twin"),
    compute=compute_bla, results=bla_results, report=bla_section,
)
