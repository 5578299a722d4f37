"""Stage ``mimo_identification``: MIMO control-relevant identification with an order scan (issue 20).

The control-relevant coprime factors of the closed-loop FRF matrix (eq. (4.4)-(4.8) for
vectors, :func:`~inferctl.identify.mimo_crfactors.mimo_control_relevant_factors`), the common
column degree RMFD fit (Lawson + SK + LM, eq. (4.9)-(4.10), covariance weighting) for every order
``m nu`` of ``[mimo] nu_range`` and the choice of ``choose_order``
(:func:`~inferctl.identify.mimo_fit.select_mimo_order`).  Graded per channel pair: data minus
model, and (on the twin) model minus truth, both in units of the data's std.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import mimo_control_relevant_factors
from inferctl.identify.mimo_fit import (
    MimoCRFit,
    MimoFitOptions,
    MimoOrderScan,
    PairDiagnostics,
    pair_diagnostics,
    select_mimo_order,
)
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.mimo_common import exact_closed_loop
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_mimo_experiment import pairs_json
from inferctl.report.sections_mimo import mimo_identification_section

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class MimoIdentificationStage:
    """The identified MIMO model.

    Attributes
    ----------
    scan : MimoOrderScan
        Criterion per order, the chosen order and every fit.
    fit : MimoCRFit
        The fit of the chosen order (``fit.model``: ``u -> [z; y]``).
    data_pairs : PairDiagnostics
        ``|T_hat - T_model| / std`` per closed-loop pair.
    truth_pairs : PairDiagnostics or None
        ``|T_model - T_true| / std`` per pair on the twin.
    """

    scan: MimoOrderScan
    fit: MimoCRFit
    data_pairs: PairDiagnostics
    truth_pairs: PairDiagnostics | None


def compute_mimo_identification(inp: StageInputs) -> MimoIdentificationStage:
    """Order scan of the MIMO control-relevant fit."""
    pl, ex = inp.get(mimo_keys.MIMO_PLANT), inp.get(mimo_keys.MIMO_EXPERIMENT)
    mi = inp.section(MimoSection)
    cl = ex.frf.closed_loop
    setup = mimo_control_relevant_factors(cl, pl.kexp.K, pl.q)
    orders = [pl.m * nu for nu in range(mi.nu_range[0], mi.nu_range[1] + 1)]
    opts = MimoFitOptions(lawson=LawsonOptions(n_lawson=mi.n_lawson, max_gn=mi.max_gn),
                          weighting="covariance")
    scan = select_mimo_order(setup, orders, options=opts,
                             input_names=pl.channels.input_names)
    fit = scan.fits[scan.chosen_order]
    w = cl.omega_rad_s
    T_model = exact_closed_loop(FrequencyResponse.from_system(fit.model, w), pl.kexp.K)
    data_pairs = pair_diagnostics(cl, T_model)
    truth_pairs = None
    if pl.truth is not None:
        est = FrequencyResponse(w, T_model, cl.outputs, cl.inputs, cl.timebase, cl.covariance)
        truth_pairs = pair_diagnostics(est, exact_closed_loop(pl.truth.frf(w), pl.kexp.K))
    inp.progress(1, 1)
    return MimoIdentificationStage(scan, fit, data_pairs, truth_pairs)


def mimo_identification_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_identification`` section of ``results.json``."""
    st = mimo_keys.MIMO_IDENTIFICATION.of(out)
    sc, fit = st.scan, st.fit
    per_order = [{"order": int(o), "criterion": float(c), "stable_under_K_exp": s,
                  "stop_reason": sc.fits[int(o)].stop_reason if int(o) in sc.fits else "failed"}
                 for o, c, s in zip(sc.orders, sc.hinf_fit_error, sc.stable_under_K_exp,
                                    strict=True)]
    return {"mimo_identification": {
        "orders": per_order, "chosen_order": int(sc.chosen_order), "reason": sc.reason,
        "nu": fit.nu, "n_par": fit.n_par, "hinf_fit_error": fit.hinf_fit_error,
        "hinf_fit_freq_hz": fit.hinf_fit_freq_hz, "n_iter": fit.n_iter,
        "stop_reason": fit.stop_reason, "stable_under_K_exp": fit.stable_under_K_exp,
        "observability_margin": fit.observability_margin,
        "data_model": pairs_json(st.data_pairs),
        "model_truth": None if st.truth_pairs is None else pairs_json(st.truth_pairs)}}


MIMO_IDENTIFICATION = Stage(
    name="mimo_identification", version="1", label="MIMO control-relevant identification",
    thesis="Ch. 4, eq. (4.4)-(4.10)",
    what="control-relevant coprime factors of the FRF matrix, RMFD fit (Lawson + SK + LM) for "
         "every order m nu of [mimo] nu_range, order chosen by the scan",
    needs=("mimo_plant", "mimo_experiment"), config=("mimo",),
    compute=compute_mimo_identification, results=mimo_identification_results,
    report=mimo_identification_section)
