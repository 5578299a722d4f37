"""Stage ``validation``: model validation for robust control (thesis Ch. 6, App. B).

The identification experiment of the ``experiment`` stage is the first data set of Sec. 6.2.2
(the thesis reuses it); the other three are run here on the twin with ``K_exp``: the same
input with new noise, new random phases, and the 0.5 Hz offset grid with a 2 s period
(:func:`~inferctl.experiment.run_validation_experiments`).  The library call
:func:`~inferctl.validate.validate_model` then gives the smallest and the consistent ``gamma``
per data set, the envelope, the parametric overbounds, the model-set bands and the twin's truth
against them.  This module only wires the configuration to those calls and converts the result
to ``results.json`` (the ``validation`` section and the data of Fig. 6.5-6.12).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inferctl.experiment.schedule import LOW_AMPLITUDE_NAME, run_planned
from inferctl.experiment.shaping import distortion_ratio
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import ValidationSection
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import experiment_schedule_of
from inferctl.report.sections_validation import validation_section
from inferctl.validate import (
    ValidationData,
    ValidationOptions,
    ValidationResult,
    datasets_from_experiments,
    dual_youla_identified,
    validate_model,
    validation_data,
    validation_to_json,
)
from inferctl.validate.api import subdivided_grid_hz
from inferctl.validate.bands import Band
from inferctl.validate.disturbance import with_distortion_variance
from inferctl.validate.overbound import Overbound

__all__: list[str] = []

FArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ValidationStage:
    """Result of the validation stage.

    Attributes
    ----------
    result : ValidationResult
        The library's result (:func:`~inferctl.validate.validate_model`).
    model_frf : FrequencyResponse
        The identified model ``[Gz; Gy]`` on the identification data set's grid (Fig. 6.6).
    n_periods : dict of str to int
        Periods applied per data set (the offset grid's periods are 2 s long).
    experiments_s : float
        Wall time of the three validation experiments (s).
    validation_s : float
        Wall time of the validation proper (s).
    """

    result: ValidationResult
    model_frf: FrequencyResponse
    n_periods: dict[str, int]
    experiments_s: float
    validation_s: float


def validation_options(v: ValidationSection) -> ValidationOptions:
    """Options of the validation from the ``[validation]`` section.

    Parameters
    ----------
    v : ValidationSection
        The ``[validation]`` section.

    Returns
    -------
    ValidationOptions
        Probability, selected bound, overbound orders and tightness target.
    """
    return ValidationOptions(probability=v.probability, bound=v.bound, combine=v.combine,
                             between_lines_zeta_safety=v.between_lines_zeta_safety,
                             max_order_u=v.max_order_u,
                             max_order_z=v.max_order_z, tightness_target=v.tightness_target,
                             amplitude_sets=(LOW_AMPLITUDE_NAME,) if v.low_amplitude > 0 else (),
                             overbound_warp=v.overbound_warp,
                             overbound_slack_margin=v.overbound_slack_margin)


def compute_validation(inp: StageInputs) -> ValidationStage:
    """Run the three further experiments of Sec. 6.2.2 (and the dense fifth) and validate the model.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``bla``, ``experiment``, ``weights``, ``identification``; reads
        ``[validation]``, ``[experiment]`` and the seed.

    Returns
    -------
    ValidationStage
        The validation result and what its figures need.
    """
    cfg = inp.cfg
    p, kexp = inp.get(keys.PLANT), inp.get(keys.KEXP).kexp
    plant = p.plant
    exp, ident = inp.get(keys.EXPERIMENT), inp.get(keys.IDENTIFICATION)
    planned = experiment_schedule_of(cfg, plant.ts_s, kexp).group("validation")
    others = tuple(e.name for e in planned)
    # the identification experiment itself is the first data set (Sec. 6.2.2)
    data: dict[str, ValidationData] = {"identification": validation_data(exp.frf, exp.multisine,
                                                                         "identification")}
    periods = {"identification": int(exp.n_periods)}
    t0 = time.perf_counter()
    for k, entry in enumerate(planned):
        # one experiment at a time: only its validation data set (no raw record) is kept;
        # the repeated input is the identification input as run (shaped)
        run = run_planned(plant, kexp.K_discrete, entry, shaped=exp.multisine)
        data.update(datasets_from_experiments({entry.name: run}))
        periods[entry.name] = int(run.record.u.size // run.multisine.period_samples)
        inp.progress(0.6 * (k + 1) / len(planned), 1.0)
    det = inp.get(keys.BLA)
    vsec = inp.section(ValidationSection)
    if vsec.disturbance_variance == "noise+distortion" and det.bla is not None:
        # the single-realization data sets: their period-to-period covariance is noise only; the
        # identification data set is the BLA, whose covariance has the distortion already
        for name in others:
            ratio = distortion_ratio(det.bla, n_periods=data[name].n_periods)
            data[name] = with_distortion_variance(data[name], det.bla.plant.omega_rad_s, ratio)
    t1 = time.perf_counter()
    dy = dual_youla_identified(ident.model, ident.Ks_exp, inp.get(keys.WEIGHTS))
    res = validate_model(dy, data, options=validation_options(vsec),
                         truth=None if p.truth is None else p.truth.frf)
    t2 = time.perf_counter()
    inp.progress(1.0, 1.0)
    model_frf = FrequencyResponse.from_system(ident.model, data["identification"].omega_rad_s)
    return ValidationStage(res, model_frf, periods, t1 - t0, t2 - t1)


#: Significant digits of the figure data in ``results.json`` (plots need no more).
_FIG_DIGITS = 6


def _round_sig(x: NDArray[Any]) -> NDArray[Any]:
    """Round a real or complex array to :data:`_FIG_DIGITS` significant digits (shorter JSON)."""
    if np.iscomplexobj(x):
        out = np.empty(x.shape, dtype=complex)
        out.real, out.imag = _round_sig(x.real), _round_sig(x.imag)
        return out
    a = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(np.isfinite(a) & (a != 0), np.floor(np.log10(np.abs(a))), 0.0)
        scale = 10.0 ** (_FIG_DIGITS - 1 - e)
        return np.where(np.isfinite(a), np.round(a * scale) / scale, a)


def _compact(obj: Any) -> Any:
    """Apply :func:`_round_sig` to every float array of a nested figure-data dict."""
    if isinstance(obj, dict):
        return {k: _compact(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "fc":
        return _round_sig(obj)
    return obj


def _band_json(b: Band, *, nominal: bool = True) -> dict[str, Any]:
    """Return a band in JSON-ready form (phases in degrees; the nominal only if asked)."""
    out: dict[str, Any] = {"nominal": b.nominal} if nominal else {}
    out.update({"mag_min": b.mag_min, "mag_max": b.mag_max,
                "phase_min_deg": np.degrees(b.phase_min), "phase_max_deg": np.degrees(b.phase_max)})
    return out


def _figures(v: ValidationStage) -> dict[str, Any]:
    """Return the data of Fig. 6.5, 6.6, 6.9-6.12 (frequencies in Hz)."""
    res = v.result
    ds = res.datasets
    ident = ds["identification"] if "identification" in ds else next(iter(ds.values()))
    figs: dict[str, Any] = {
        "fig6_5": {name: {"freqs_hz": d.freqs_hz, "z": d.disturbance_bound[:, 0],
                          "y": d.disturbance_bound[:, 1], "u": d.disturbance_bound[:, 2]}
                   for name, d in ds.items()},
        "fig6_6": {"dataset": ident.name, "freqs_hz": ident.freqs_hz, "Gz": ident.plant[:, 0],
                   "Gy": ident.plant[:, 1], "Gz_radius": ident.plant_radius[:, 0],
                   "Gy_radius": ident.plant_radius[:, 1],
                   "Gz_model": v.model_frf.response(0, 0), "Gy_model": v.model_frf.response(1, 0)},
    }
    # the overbounds on the truth's check grid (10x the local line spacing), with or without a
    # truth: the figure's ratio |Delta_true| / |W| is the coverage check itself, and a recorded
    # run's figure data equal the twin run's
    f_fine = subdivided_grid_hz(res.envelope.freqs_hz, ValidationOptions().fine_factor)
    w_fine = 2 * np.pi * f_fine
    fig69: dict[str, Any] = {"fine_freqs_hz": f_fine, "overbound_u": res.overbound_u.magnitude(w_fine),
                             "overbound_z": res.overbound_z.magnitude(w_fine)}
    if res.truth is not None:
        fig69.update({"truth_freqs_hz": res.truth.fine_freqs_hz,
                      "truth_delta_u": res.truth.fine_delta_u, "truth_delta_z": res.truth.fine_delta_z,
                      "truth_envelope_delta_u": res.truth.delta_u,
                      "truth_envelope_delta_z": res.truth.delta_z})
    figs["fig6_9"] = fig69
    b, bp = res.bands, res.bands_parametric
    figs["fig6_10"] = {"freqs_hz": b.freqs_hz, **{k: _band_json(x) for k, x in b.factors.items()},
                       "data": {n: {"freqs_hz": p.freqs_hz, "Nz": p.factors[:, 0],
                                    "Ny": p.factors[:, 1], "D": p.factors[:, 2]}
                                for n, p in res.data_points.items()}}
    for fig_id, bands in (("fig6_11", b), ("fig6_12", bp)):
        figs[fig_id] = {"freqs_hz": bands.freqs_hz,
                        "exact": {k: _band_json(x) for k, x in bands.exact.items()},
                        "appendix_b": {k: _band_json(x, nominal=False)
                                       for k, x in bands.appendix_b.items()}}
    figs["fig6_11"]["data"] = {n: {"freqs_hz": p.freqs_hz, "Gz": p.plant[:, 0], "Gy": p.plant[:, 1]}
                               for n, p in res.data_points.items()}
    return {k: _compact(x) for k, x in figs.items()}


def overbound_scan_json(ob: Overbound) -> dict[str, Any]:
    """Return the per-order table of an overbound (issue 16, item 2) and its certificates.

    Parameters
    ----------
    ob : Overbound
        A fit of :func:`~inferctl.validate.overbound.fit_overbound`.

    Returns
    -------
    dict
        ``per_order``: per order the smallest achievable largest ``|W|/gamma`` (``minimax``,
        non-increasing in the order), and the median, p90, largest and geometric mean of
        ``|W|/gamma`` of that order's fit; ``lift`` (gain raised after the factorization, 1 if
        the fit's margin sufficed) and ``factor_error`` (largest relative error of ``|W|^2`` against ``R/Q``).
    """
    return {"per_order": {"order": [r.order for r in ob.per_order],
                          "minimax": [r.minimax for r in ob.per_order],
                          "median": [r.median for r in ob.per_order],
                          "p90": [r.p90 for r in ob.per_order],
                          "max": [r.max for r in ob.per_order],
                          "geo_mean": [r.geo_mean for r in ob.per_order]},
            "lift": ob.lift, "factor_error": ob.factor_error}


def validation_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``validation`` (issue 8, item 8) and the data of Fig. 6.5-6.12.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.VALIDATION.of(out)``.

    Returns
    -------
    dict
        Top-level results sections ``validation`` and ``figures``.
    """
    v: ValidationStage = keys.VALIDATION.of(out)
    section = validation_to_json(v.result)
    for blk in ("u", "z"):
        section[f"overbound_{blk}"].update(overbound_scan_json(getattr(v.result, f"overbound_{blk}")))
    section["n_periods"] = dict(v.n_periods)
    section["identification_dataset"] = "the identification experiment (stage experiment)"
    section["stage_timings_s"] = {"experiments": v.experiments_s, "validation": v.validation_s}
    return {"validation": section, "figures": _figures(v)}


VALIDATION = Stage(
    name="validation", version="1", label="model validation (its data sets)", thesis="Ch. 6, App. B",
    what="the identification data set and four more closed-loop experiments (same input, new "
         "noise; new phases; 0.5 Hz offset grid; dense 0.05 Hz lines to 30 Hz; optionally the "
         "same input at a lower amplitude), disturbance "
         "model (eq. 6.29-6.34), dual-Youla "
         "perturbations: smallest (Prop. 6.1, GSSV-checked) and largest consistent gamma per "
         "frequency, automatic overbounds W_u, W_z, model-set bands (App. B), the twin's true "
         "Delta against them",
    needs=("plant", "kexp", "bla", "experiment", "weights", "identification"),
    config=("validation", "experiment", "seed", "twin"),
    compute=compute_validation, results=validation_results, report=validation_section,
)
