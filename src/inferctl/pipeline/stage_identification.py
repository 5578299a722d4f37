"""Stage ``identification``: control-relevant coprime-factor identification (thesis Ch. 4).

The compute step is :func:`inferctl.pipeline.identify_stage.identification_stage`.
:func:`identification_results` is the one place where the pipeline reads the fields of the
fitted :class:`~inferctl.identify.CRFit`; the report reads only what it writes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import IdentificationSection
from inferctl.pipeline.identify_stage import IdentificationStage, identification_stage
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.summary_results import fine_model_response
from inferctl.report.figures import Snapshots
from inferctl.report.sections_ident import identification_section

__all__: list[str] = []


def compute_identification(inp: StageInputs) -> IdentificationStage:
    """Identify the control-relevant model from the closed-loop FRF of the experiment.

    Parameters
    ----------
    inp : StageInputs
        Needs ``experiment``, ``kexp``, ``weights``; reads ``[identification]``.

    Returns
    -------
    IdentificationStage
        Factors, fit and order scan.
    """
    idc = inp.section(IdentificationSection)
    return identification_stage(
        inp.get(keys.EXPERIMENT), inp.get(keys.KEXP).kexp, inp.get(keys.WEIGHTS), order=idc.order,
        n_lawson=idc.n_lawson,
        order_range=(idc.order_range[0], idc.order_range[1]) if idc.order_range else None,
        progress=inp.progress)


def identification_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``identification`` and the data of Fig. 4.13-4.17 and the order scan.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.IDENTIFICATION.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    ident: IdentificationStage = keys.IDENTIFICATION.of(out)
    fit = ident.fit
    F, M = ident.factors.data, fit.factors_model
    f = F.freqs_hz
    eq = np.asarray(fit.equiripple_points, dtype=int)
    section = {
        "order": int(fit.order),
        "n_par": int(fit.n_par),
        "lawson_iterations": int(fit.n_iter),
        "best_iteration": int(fit.best_iteration),
        "criterion_per_iteration": fit.criterion_per_iteration,
        "hinf_per_iteration": fit.hinf_per_iteration,
        "hinf_fit_error": float(fit.hinf_fit_error),
        "hinf_fit_freq_hz": float(fit.hinf_fit_freq_hz),
        "condition_number": float(fit.condition_number),
        "equiripple_freqs_hz": fit.equiripple_freqs_hz,
        "n_equiripple_1pct": int(fit.n_equiripple_1pct),
        "stable_under_K_exp": fit.stable_under_K_exp,
        "lawson_stop_reason": fit.stop_reason,
        "order_selection": {"orders": ident.orders, "hinf_fit_error": ident.order_errors,
                            "stable_under_K_exp": ident.order_stable, "reason": ident.order_reason,
                            "restarted": list(ident.order_restarted),
                            "non_monotone": list(ident.order_non_monotone),
                            "lawson_stop_reasons": list(ident.order_stop_reasons)},
        "freqs_hz": f,
        "sigma_final": fit.sigma,
    }
    it = np.arange(1, len(fit.criterion_per_iteration) + 1)
    pm = ident.plant_model_frf
    figures = {
        "fig4_13": {"freqs_hz": f, "data": F.data[:, :, 0], "model": M.data[:, :, 0]},
        "fig4_14": {"iteration": it, "criterion": fit.criterion_per_iteration,
                    "hinf": fit.hinf_per_iteration},
        "fig4_15": {"freqs_hz": f,
                    "snapshots": Snapshots.of(fit.lawson_weights, fit.n_iter).to_json()},
        "fig4_16": {"freqs_hz": f, "final": fit.sigma, "equiripple_freqs_hz": f[eq],
                    "equiripple_sigma": fit.sigma[eq],
                    "snapshots": Snapshots.of(fit.error_sigma, fit.n_iter).to_json()},
        "fig4_17": {"freqs_hz": f, "Gy_model": pm.response("y", 0), "Gz_model": pm.response("z", 0),
                    "fine": fine_model_response(ident.model, f)},
        "order_selection": {"orders": ident.orders, "hinf_fit_error": ident.order_errors},
    }
    return {"identification": section, "figures": figures}


IDENTIFICATION = Stage(
    name="identification", version="2", label="control-relevant identification", thesis="Ch. 4",
    what="control-relevant coprime factors (eq. 4.8) from the closed-loop FRF, RMFD fit by SK + "
         "Gauss-Newton inside Lawson's iteration (eq. 4.10) on an orthonormal polynomial basis, "
         "order scan",
    needs=("kexp", "experiment", "weights"), config=("identification",),
    compute=compute_identification, results=identification_results, report=identification_section,
)
