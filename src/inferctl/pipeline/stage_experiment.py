"""Stages ``experiment`` (closed-loop multisine FRFs, Sec. 2.2) and ``weights`` (Sec. 4.5.2)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, replace
from typing import Any

import control
import numpy as np

from inferctl.design.kexp import gy_magnitude_at
from inferctl.design.tracking import TrackingSpec, kappa_from_frf
from inferctl.design.weights import LeadLagIntegrator, Weights
from inferctl.errors import DataError
from inferctl.experiment.records_check import check_loop_controller
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import ExperimentSection, WeightsSection
from inferctl.pipeline.progress import fraction_progress
from inferctl.pipeline.stage import Stage, StageInputs, report_by_truth
from inferctl.pipeline.stage_bla import bla_summary
from inferctl.pipeline.stage_plant import PlantStage
from inferctl.pipeline.stages import IdentificationExperiment, identification_experiment
from inferctl.pipeline.summary_results import fine_model_response
from inferctl.report.sections_plant import experiment_section
from inferctl.report.sections_recorded import recorded_experiment_section

__all__: list[str] = []


def compute_experiment(inp: StageInputs) -> IdentificationExperiment:
    """Run the identification experiment with the tuned ``K_exp``.

    Records of it must have been made with the run's ``K_exp``
    (:func:`~inferctl.experiment.records_check.check_loop_controller`: a record made with
    another controller would give a wrong model silently).

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp`` and ``bla`` (the shaped excitation of the detection stage).

    Returns
    -------
    IdentificationExperiment
        FRFs with covariance, the BLA, the truth (if any) and the FEM model on the grid.
    """
    p: PlantStage = inp.get(keys.PLANT)
    check_loop_controller(p.plant, inp.get(keys.KEXP).kexp.K_discrete,
                          n_transient=inp.section(ExperimentSection).n_transient_periods)
    return identification_experiment(inp.cfg, p.plant, inp.get(keys.KEXP).kexp, fem=p.fem,
                                     shaped=inp.get(keys.BLA).excitation,
                                     progress=fraction_progress(inp.progress))


def experiment_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``experiment``, ``frf``, the SNR in ``twin`` and Fig. 2.3, 2.5 data.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.EXPERIMENT.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    exp: IdentificationExperiment = keys.EXPERIMENT.of(out)
    plant, truth = exp.frf.plant, exp.truth
    std = plant.std()
    f = plant.freqs_hz
    gy, gz = plant.response("y", 0), plant.response("z", 0)
    figures: dict[str, Any] = {
        "fig2_3": {"freqs_hz": f, "Gz": gz, "Gy": gy, "Gz_std": std[:, 0, 0], "Gy_std": std[:, 1, 0]}}
    fem = {} if exp.fem_frf is None else {"fig2_5": {
        "freqs_hz": f, "Gy_fem": exp.fem_frf.response("y", 0), "Gz_fem": exp.fem_frf.response("z", 0),
        "fine": fine_model_response(keys.PLANT.of(out).fem.sys, f)}}
    ms = exp.multisine
    if truth is None or exp.accuracy is None:  # no truth: no error figure, no accuracy
        return {"plant_source": {"snr_y_db": exp.snr_y_db, "snr_z_db": exp.snr_z_db},
                "experiment": {"n_periods": exp.n_periods, "n_periods_used": exp.frf.n_periods_used,
                               "period_s": ms.period_s, "n_freq": int(ms.n_freq),
                               "crest_factor": float(ms.crest_factor), "rms_a": float(ms.rms)},
                "frf": {"freqs_hz": f, "Gy": gy, "Gz": gz, "Gy_std": std[:, 1, 0],
                        "Gz_std": std[:, 0, 0]},
                "figures": {**figures, **fem}}
    gy_t, gz_t = truth.response("y", 0), truth.response("z", 0)
    figures["fig2_3b"] = {"freqs_hz": f, "rel_error_gy": np.abs(gy - gy_t) / np.abs(gy_t),
                          "rel_error_gz": np.abs(gz - gz_t) / np.abs(gz_t),
                          "rel_std_gy": std[:, 1, 0] / np.abs(gy)}
    figures.update(fem)
    return {
        "twin": {"snr_y_db": exp.snr_y_db, "snr_z_db": exp.snr_z_db},
        "experiment": {
            "n_periods": exp.n_periods,
            "n_periods_used": exp.frf.n_periods_used,
            "period_s": exp.multisine.period_s,
            "n_freq": int(exp.multisine.n_freq),
            "crest_factor": float(exp.multisine.crest_factor),
            "rms_a": float(exp.multisine.rms),
            "n_realizations": 1 if exp.bla is None else exp.bla.n_realizations,
            "n_lines_shaped": 0 if exp.shaped is None else exp.shaped.n_shaped,
            **({} if exp.bla is None else {"bla": bla_summary(exp.bla, truth)}),
        },
        "frf": {**asdict(exp.accuracy), "freqs_hz": f, "Gy": gy, "Gz": gz,
                "Gy_std": std[:, 1, 0], "Gz_std": std[:, 0, 0], "Gy_true": gy_t, "Gz_true": gz_t},
        "figures": figures,
    }


def weights_stage(w: WeightsSection, gy: FrequencyResponse | control.LTI,
                  plant: FrequencyResponse | None = None) -> Weights:
    """Weights of Sec. 4.5.2 with the ``W1`` gain set for ``|W1 Gy| = 1`` at the bandwidth.

    The gain is computed once from the measured FRF of ``Gy`` and then used for both the
    identification criterion and the synthesis, as the triangle inequality (4.3) requires.
    With ``criterion = "tracking"`` the ``y`` reference model's ``kappa = Gy(0)/Gz(0)`` is fixed
    here too, from the measured FRF (:func:`inferctl.design.tracking.kappa_from_frf`), so that
    every design and every grading downstream uses one criterion.

    Parameters
    ----------
    w : WeightsSection
        The ``[weights]`` section.
    gy : FrequencyResponse or control.LTI
        Measured FRF (or a model) of ``Gy``.
    plant : FrequencyResponse, optional
        Measured 2x1 FRF ``[Gz; Gy]``; needed for the tracking criterion.

    Returns
    -------
    Weights
        The weights with the ``W1`` gain set.
    """
    shape = LeadLagIntegrator(gain=1.0, fz_hz=w.w1_fz_hz, fp_hz=w.w1_fp_hz, fi_hz=w.w1_fi_hz,
                              fr_hz=w.w1_fr_hz)
    fb = w.w1_bandwidth_hz
    mag_w1 = float(np.abs(shape.freqresp(np.array([2 * np.pi * fb])))[0])
    gain = 1.0 / (mag_w1 * gy_magnitude_at(gy, fb))
    tracking = None
    if w.criterion == "tracking":
        if plant is None:
            raise DataError("the tracking criterion needs the measured 2x1 FRF [Gz; Gy] for kappa")
        tracking = TrackingSpec(corner_hz=w.tracking_corner_hz, dc_gain=w.tracking_dc_gain,
                                kappa=kappa_from_frf(plant))
    return Weights(w1=replace(shape, gain=gain), alpha=w.alpha, tr_fb_hz=w.tr_fb_hz,
                   beta1=w.beta1, beta2=w.beta2, tracking=tracking)


def weights_to_json(weights: Weights) -> dict[str, Any]:
    """JSON view of the weights (Hz parameters).

    Parameters
    ----------
    weights : Weights
        The weights.

    Returns
    -------
    dict
        ``alpha``, ``tr_fb_hz``, ``beta1``, ``beta2`` and ``w1`` (for a lead-lag ``W1``).
    """
    w1 = weights.w1
    out: dict[str, Any] = {"alpha": weights.alpha, "tr_fb_hz": weights.tr_fb_hz,
                           "beta1": weights.beta1, "beta2": weights.beta2}
    if isinstance(w1, LeadLagIntegrator):
        out["w1"] = {"gain": w1.gain, "fz_hz": w1.fz_hz, "fp_hz": w1.fp_hz, "fi_hz": w1.fi_hz,
                     "fr_hz": w1.fr_hz}
    t = weights.tracking
    out["criterion"] = "thesis" if t is None else "tracking"
    if t is not None:
        out["tracking"] = {"corner_hz": t.corner_hz, "dc_gain": t.dc_gain, "kappa": t.kappa}
    return out


def compute_weights(inp: StageInputs) -> Weights:
    """Weights with the ``W1`` gain from the measured ``Gy``.

    Parameters
    ----------
    inp : StageInputs
        Needs ``experiment``.

    Returns
    -------
    Weights
        The weights.
    """
    plant = inp.get(keys.EXPERIMENT).frf.plant
    return weights_stage(inp.section(WeightsSection), plant["y", "u"], plant)


def weights_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``weights``.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.WEIGHTS.of(out)``.

    Returns
    -------
    dict
        ``{"weights": ...}``.
    """
    return {"weights": weights_to_json(keys.WEIGHTS.of(out))}


EXPERIMENT = Stage(
    name="experiment", version="3", label="identification experiment", thesis="Sec. 2.2.3",
    what="1200 s closed-loop random-phase multisine on r_u (1..499 Hz, 1 s period) in 8 "
         "realizations with the distorted lines lowered, 10 transient periods dropped per "
         "realization, averaged FRFs (BLA) with per-frequency covariance (noise + distortion), "
         "compared with the twin's exact FRF",
    needs=("plant", "kexp", "bla"), config=("seed", "experiment"), compute=compute_experiment,
    results=experiment_results,
    report=report_by_truth(experiment_section, recorded_experiment_section, lambda r: "twin" in r),
)

WEIGHTS = Stage(
    name="weights", version="1", label="weights", thesis="Sec. 4.5.2, eq. (4.18)",
    what="loop-shaping weight W1 (gain set for |W1 Gy| = 1 at 60 Hz on the measured FRF), Tr, "
         "W and V, shared by identification and synthesis (eq. 4.3)",
    needs=("experiment",), config=("weights",), compute=compute_weights, results=weights_results,
    cached=False,
)
