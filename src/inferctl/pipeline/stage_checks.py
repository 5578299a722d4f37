"""Stage ``checks``: the run's warnings, so that no step fails silently (issue 12).

Each check reads the frozen results of the stages before it and yields a warning with a
code; ``results.json`` gets ``warnings`` (a list of ``{"code", "stage", "message"}``) and
the report a section listing them.  Codes:

``kexp_low_margin``
    ``K_exp``'s margins on the identification FRF are below the ``[kexp]`` minima.
``kexp_adapted``
    The safe tuning lowered the ``K_exp`` gain or moved its corners (:mod:`inferctl.design.kexp_safe`).
``kexp_pilot_retried``
    A pilot was unbounded or not periodic and was rerun at a lower gain.
``orders_dropped``
    Orders of the scan whose fit is not stabilized by ``K_exp`` were excluded.
``order_scan_not_monotone``
    Orders still fitting worse than a lower order after the restarts.
``lawson_cap``
    Lawson's iteration stopped at its cap while the max error still improved.
``unstable_on_twin``
    A designed controller does not stabilize the twin (its criterion on the truth is then
    not a performance number).
``model_truth_disagreement``
    ``J9(K4_NP)/J9(K9_NP)`` on the model and on the twin's exact FRF differ by more than 10 %.
``model_underestimates_criterion``
    ``J9(K9_NP)`` on the twin's exact FRF is more than 15 % above the model's prediction
    (the message names the measured delay when ``K_exp`` had to adapt its corners to it).

``kexp_adapted`` names its cause per missed margin: the measured delay when its phase lag at
that margin's frequency is 5 deg or more, otherwise the plant near that frequency.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from inferctl.design.kexp_pilot import PilotTuning
from inferctl.design.kexp_safe import margins_ok
from inferctl.design.names import ControllerName as Ctrl
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.control_stages import ControllerStage
from inferctl.pipeline.kexp_steps import KexpStage
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.report.document import Section, Table

__all__ = ["RunWarning"]

#: Relative disagreement of the model's and the truth's J9 ratio that raises a warning.
_RATIO_TOL = 0.10
#: Relative excess of J9(truth, K9_NP) over J9(model, K9_NP) that raises a warning.
_GAP_TOL = 0.15


@dataclass(frozen=True)
class RunWarning:
    """One warning of the run.

    Attributes
    ----------
    code : str
        Machine-readable code (module docstring).
    stage : str
        The stage it concerns.
    message : str
        What happened, with the numbers.
    """

    code: str
    stage: str
    message: str


def _kexp_warnings(up: Mapping[str, Any]) -> list[RunWarning]:
    out = []
    kx, m = keys.KEXP.of(up), keys.KEXP_MARGINS.of(up).from_frf
    if not margins_ok(m, kx.limits):
        out.append(RunWarning("kexp_low_margin", "kexp_margins", (
            f"K_exp margins on the identification FRF: {m.gain_margin_db:.2f} dB, "
            f"{m.phase_margin_deg:.1f} deg, max |S| {m.modulus_margin_db:.2f} dB; minima "
            f"{kx.limits.min_gain_margin_db} dB, {kx.limits.min_phase_margin_deg} deg, max |S| "
            f"{kx.limits.max_sensitivity_db} dB")))
    pt = kx.pilot
    if pt is None:  # a K_exp given with the records: no pilot, no tuning
        return out
    t = pt.tuning
    if t.gain_factor < 1 or t.corners_adapted:
        out.append(RunWarning("kexp_adapted", "kexp", (
            f"K_exp adapted on the pilot FRF: {_adaptation_cause(kx, pt)}; now gain "
            f"x{t.gain_factor:.3g}, corners fp {t.kexp.params.fp_hz:.4g} Hz, fr "
            f"{t.kexp.params.fr_hz:.4g} Hz, crossover {t.kexp.crossover_hz:.3g} Hz")))
    if len(pt.attempts) > 1:
        out.append(RunWarning("kexp_pilot_retried", "kexp", (
            f"{len(pt.attempts) - 1} pilot(s) unbounded or not periodic; the pilot ran at "
            f"x{pt.attempts[-1].gain_factor:.3g} of the model-tuned gain")))
    return out


def _adaptation_cause(kx: KexpStage, pt: PilotTuning) -> str:
    """Name what made the target tuning fail its minima: the delay, or the plant near a frequency.

    For every margin of the original corners at the target crossover that misses its minimum,
    the phase lag of the measured excess delay at that margin's frequency (``360 f d Ts`` deg)
    is compared with 5 deg: above, the delay is named; below, the pilot FRF's difference from
    the model near that frequency (a mode that moved) is.
    """
    m, lim = pt.tuning.margins_at_target, kx.limits
    ts = float(kx.kexp.K_discrete.dt or 0.0)
    d = float(pt.delay_samples)
    misses = [(name, v, f) for name, v, f, bad in (
        ("gain margin", f"{m.gain_margin_db:.3g} dB < {lim.min_gain_margin_db:.3g} dB", m.gain_margin_hz,
         m.gain_margin_db < lim.min_gain_margin_db),
        ("phase margin", f"{m.phase_margin_deg:.3g} deg < {lim.min_phase_margin_deg:.3g} deg",
         m.phase_margin_hz, m.phase_margin_deg < lim.min_phase_margin_deg),
        ("modulus margin", f"{m.modulus_margin_db:.3g} dB > {lim.max_sensitivity_db:.3g} dB",
         m.modulus_margin_hz, m.modulus_margin_db > lim.max_sensitivity_db)) if bad]
    if not misses:
        return "the target crossover's margins met the minima only at a lower gain"
    parts = []
    for name, v, f in misses:
        lag = 360.0 * f * d * ts if np.isfinite(f) else 0.0
        why = (f"the measured delay of {d:.2f} samples beyond the model lags {lag:.1f} deg there"
               if lag >= 5.0 else
               f"the pilot FRF differs from the model near {f:.4g} Hz (a moved mode; the measured "
               f"delay of {d:.2f} samples lags only {lag:.1f} deg there)")
        parts.append(f"{name} {v} at {f:.4g} Hz: {why}")
    return "; ".join(parts)


def _ident_warnings(up: Mapping[str, Any]) -> list[RunWarning]:
    out = []
    ident = keys.IDENTIFICATION.of(up)
    dropped = [int(n) for n, s in zip(ident.orders, ident.order_stable, strict=True) if s is False]
    if dropped:
        out.append(RunWarning("orders_dropped", "identification",
                              f"orders {dropped} of the scan are not stabilized by K_exp and were "
                              f"excluded; the chosen order is {int(ident.fit.order)}"))
    if ident.order_non_monotone:
        out.append(RunWarning("order_scan_not_monotone", "identification",
                              f"orders {list(ident.order_non_monotone)} fit worse than a lower "
                              "order even after restarts"))
    capped = [int(n) for n, r in zip(ident.orders, ident.order_stop_reasons, strict=False)
              if r == "cap"]
    if ident.fit.stop_reason == "cap":
        capped.append(int(ident.fit.order))
    if capped:
        out.append(RunWarning("lawson_cap", "identification",
                              f"Lawson's iteration reached its cap while still improving for "
                              f"order(s) {sorted(set(capped))} (the final fit is marked last)"))
    return out


def _ratio(j: Mapping[str, Any]) -> float:
    a, b = j.get(Ctrl.K4_NP, {}).get("J9"), j.get(Ctrl.K9_NP, {}).get("J9")
    return float(a / b) if a is not None and b else float("nan")


def _nominal_warnings(up: Mapping[str, Any]) -> list[RunWarning]:
    out: list[RunWarning] = []
    st: ControllerStage = keys.NOMINAL.of(up)
    tr = st.truth
    if tr is None:  # a plant without truth: no stability on the twin, no criterion on the truth
        return out
    bad = sorted(k for k, s in tr.stable_on_twin.items() if not s)
    if bad:
        out.append(RunWarning("unstable_on_twin", "nominal",
                              f"controllers {bad} do not stabilize the twin; their J on the truth is "
                              "not a performance number"))
    rm = _ratio(st.J_model)
    rt = _ratio(tr.J_truth)
    if np.isfinite(rm) and np.isfinite(rt) and abs(rm - rt) > _RATIO_TOL * abs(rt):
        out.append(RunWarning("model_truth_disagreement", "nominal",
                              f"J9(K4_NP)/J9(K9_NP) is {rm:.3g} on the model but {rt:.3g} on the "
                              "twin's exact FRF"))
    jm = st.J_model.get(Ctrl.K9_NP, {}).get("J9")
    jt = tr.J_truth.get(Ctrl.K9_NP, {}).get("J9")
    if jm and jt is not None and jt > (1 + _GAP_TOL) * jm:
        pt = keys.KEXP.of(up).pilot
        delay = None if pt is None else pt.delay_samples
        adapted = pt is not None and bool(pt.tuning.corners_adapted)
        cause = (f"; the pilot measured {delay:.2f} samples of delay (K_exp adapted to it), which "
                 "the rational model of the chosen order does not capture over the whole band"
                 if adapted and delay is not None else
                 "; the model's error is not explained by a delay K_exp had to adapt to (look at "
                 "the order scan and the validation bands)")
        out.append(RunWarning("model_underestimates_criterion", "nominal",
                              f"J9(K9_NP) is {jt:.4g} on the twin's exact FRF, "
                              f"{100 * (jt / jm - 1):.0f} % above the model's {jm:.4g}{cause}"))
    return out


def collect_warnings(up: Mapping[str, Any]) -> tuple[RunWarning, ...]:
    """Run every check on the upstream stage results.

    Parameters
    ----------
    up : Mapping
        Results of ``kexp``, ``kexp_margins``, ``identification`` and ``nominal``.

    Returns
    -------
    tuple of RunWarning
        The warnings, in stage order.
    """
    return (*_kexp_warnings(up), *_ident_warnings(up), *_nominal_warnings(up))


def _compute(inp: StageInputs) -> tuple[RunWarning, ...]:
    return collect_warnings(inp.up)


def warnings_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``warnings``, a list of ``{"code", "stage", "message"}``.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.CHECKS.of(out)``.

    Returns
    -------
    dict
        ``{"warnings": [...]}``.
    """
    return {"warnings": [{"code": w.code, "stage": w.stage, "message": w.message}
                         for w in keys.CHECKS.of(out)]}


def warnings_section(results: Mapping[str, Any]) -> Section:
    """Report section listing the warnings of the run.

    Parameters
    ----------
    results : Mapping
        ``results.json`` data; reads ``warnings``.

    Returns
    -------
    Section
        The section.
    """
    s = Section("Warnings")
    ws = results.get("warnings") or []
    if not ws:
        s.text("No check raised a warning.")
        return s
    s.table(Table("Checks that did not pass", ("code", "stage", "message"),
                  tuple((w["code"], w["stage"], w["message"]) for w in ws)))
    return s


CHECKS = Stage(
    name="checks", version="1", label="checks and warnings", thesis="Ch. 4-5 (diagnostics)",
    what="warnings with codes: K_exp margins below the minima or adapted, orders dropped, order "
         "scan not monotone, Lawson cap reached, controllers unstable on the twin, model and "
         "truth disagreeing",
    needs=("kexp", "kexp_margins", "identification", "nominal"), config=(),
    compute=_compute, results=warnings_results, report=warnings_section, cached=False,
)
