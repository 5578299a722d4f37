"""The report's first screen and its summary section: what to deploy, why, and the headline.

Reads ``results["summary"]`` (the recommendation and the headline ratios, computed by the
pipeline: :mod:`inferctl.pipeline.summary_results`), the validation's coverage, the guarantee,
the run's warnings and the invariant check (:mod:`inferctl.report.invariants`).  A run on
recorded data (``plant_source`` in the results, no twin) says so in every sentence and makes
no claim that needs the twin's truth.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping
from typing import Any

from inferctl._paths import get_path as _get
from inferctl.design.names import ControllerName as Ctrl
from inferctl.report.common import THESIS, fmt
from inferctl.report.document import Section, Table
from inferctl.report.invariants import check_invariants

__all__ = ["is_recorded", "lead_html", "run_warnings", "summary_section"]

_THESIS_WC = {"ratio_wc": 4.55, "ratio_wc_np": 6.48}


def is_recorded(r: Mapping[str, Any]) -> bool:
    """Whether the run is on recorded data (no twin, no truth).

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    bool
        ``True`` for a run on recorded data (its plant stage writes ``plant_source``).
    """
    return "plant_source" in r or _get(r, "summary", "has_twin") is False


def run_warnings(r: Mapping[str, Any]) -> list[str]:
    """Collect every warning of the run.

    Invariant violations, the robust stage's, the checks' and the recommendation's caveat.

    Parameters
    ----------
    r : Mapping
        The results dict (``invariants`` if the run stored them, else checked here).

    Returns
    -------
    list of str
        The warnings, most severe first.
    """
    inv = r.get("invariants")
    out = [f"self-check: {v['code']}: {v['message']}" for v in inv] if isinstance(inv, list) else \
        [f"self-check: {v}" for v in check_invariants(r)]
    caveat = _get(r, "summary", "recommended", "caveat")
    if caveat:
        out.insert(0, f"recommendation: {caveat}")
    out += [str(w) for w in (_get(r, "robust", "warnings") or [])]
    out += [f"{w.get('stage', '')}: {w.get('message', '')}" if isinstance(w, Mapping) else str(w)
            for w in (r.get("warnings") or [])]
    return out


def _pct(x: Any) -> str:
    return "-" if x is None else f"{100 * float(x):.1f} %"


def _steps_cell(m: Mapping[str, Any] | None, key: str, spec: str) -> str:
    if m is None:
        return "unstable" if key else "-"
    return fmt(m.get(key), spec)


def _rec_table(rec: Mapping[str, Any], r: Mapping[str, Any], recorded: bool) -> Table:
    sm, st = rec.get("steps_model"), rec.get("steps_twin")
    rows: list[tuple[str, str]] = [("guaranteed worst case J_WC(P9)", fmt(rec.get("J_wc_P9"), "{:.4g}"))]
    if recorded:
        rows.append(("J9 predicted on the identified model", fmt(rec.get("J_model"), "{:.4g}")))
    else:
        rows.append(("J9 measured on the twin's exact FRF", fmt(rec.get("J_truth"), "{:.4g}")))
        rows.append(("J9 on the identified model", fmt(rec.get("J_model"), "{:.4g}")))
    for label, key, spec in (("z final / step", "final_ratio", "{:.3f}"),
                             ("z overshoot [%]", "overshoot_pct", "{:.1f}"),
                             ("z settling 2 % [s]", "settling_time_s", "{:.3f}"),
                             ("peak |u| [A]", "peak_u", "{:.3g}")):
        cell = _steps_cell(sm, key, spec)
        if not recorded:
            cell += " / " + _steps_cell(st, key, spec)
        rows.append((label + (" (model)" if recorded else " (model / twin)"), cell))
    g = _get(r, "robust", "guarantee", rec.get("name", ""))
    if g and not recorded:
        rows.append(("guarantee J(truth) <= J_WC on the twin",
                     "holds" if g.get("holds") else ("no guarantee" if not g.get("applies") else "FAILS")))
    return Table(f"{rec.get('name')}: what it guarantees and does", ("quantity", "value"), tuple(rows))


def _headline_rows(r: Mapping[str, Any], recorded: bool) -> tuple[tuple[str, str, str], ...]:
    h = _get(r, "summary", "headline") or {}
    rb = r.get("robust") or {}
    nom_ratio = h.get("ratio_nominal", _get(r, "nominal", "ratio_model"))
    rows = [("J9(K4_NP)/J9(K9_NP), identified model", fmt(THESIS["ratio_nominal"]), fmt(nom_ratio))]
    if "robust" in r:
        wc_np = h.get("ratio_wc_np", rb.get("ratio_wc_np"))
        wc = _get(rb, "J", Ctrl.K9_NP, "J_wc", "P9")
        np_inf = Ctrl.K9_NP in (rb.get("J") or {}) and (wc is None or not math.isfinite(float(wc)))
        rows += [("J_WC(P9,K4_RP)/J_WC(P9,K9_RP)", fmt(_THESIS_WC["ratio_wc"]),
                  fmt(h.get("ratio_wc", rb.get("ratio_wc")))),
                 ("J_WC(P9,K9_NP)/J_WC(P9,K9_RP)", fmt(_THESIS_WC["ratio_wc_np"]),
                  "inf (K9_NP not robustly stable)" if wc_np is None and np_inf else fmt(wc_np))]
    cov = _get(r, "validation", "coverage_truth")
    if cov and not recorded:
        rows.append(("coverage of the truth by the model set (u / z)", "-",
                     f"{_pct(cov.get('gamma_u_consistent'))} / {_pct(cov.get('gamma_z_consistent'))}"))
    if not recorded and "guarantee_holds" in rb:
        rows.append(("guarantee J(truth) <= J_WC, all controllers", "-",
                     "holds" if rb["guarantee_holds"] else "FAILS"))
    return tuple(rows)


def lead_html(r: Mapping[str, Any]) -> str:
    """Render the first screen.

    The controller to deploy and why, its guarantee and performance, the headline ratios
    against the thesis, the coverage and the warnings.

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    str
        An HTML block (``<div class='lead'>``).
    """
    recorded = is_recorded(r)
    rec = _get(r, "summary", "recommended")
    parts = []
    if rec:
        name = html.escape(str(rec["name"]))
        head = f"Deploy {name}" + (" (with a caveat)" if rec.get("caveat") else "")
        parts.append(f"<h2>{head}</h2><p>{html.escape(rec['reason'])} "
                     f"File: <code>{html.escape(rec['export_file'])}</code> (.h, .mat beside it); "
                     "every exported controller's status: <code>controllers/README.md</code>."
                     + (" Recorded data: every figure is predicted on the identified model and "
                        "its validated set; nothing was run or graded on a truth." if recorded else "")
                     + "</p>")
        tables = [_rec_table(rec, r, recorded)]
    else:
        parts.append("<h2>No recommendation yet</h2><p>The run stopped before the robust stage "
                     "(Ch. 7): the controller to deploy is chosen by its guaranteed worst case, "
                     "which needs the validated model set. Run all stages.</p>")
        tables = []
    tables.append(Table("Headline against the thesis" + (" (recorded data)" if recorded else ""),
                        ("quantity", "thesis", "this run"), _headline_rows(r, recorded)))
    parts.append("<div class='cols'>" + "".join(t.to_html() for t in tables) + "</div>")
    warns = run_warnings(r)
    if warns:
        shown = warns[:5]
        more = f"<li>... and {len(warns) - 5} more (Summary section)</li>" if len(warns) > 5 else ""
        parts.append("<p class='warn'>Warnings:</p><ul class='warn'>"
                     + "".join(f"<li>{html.escape(w)}</li>" for w in shown) + more + "</ul>")
    else:
        parts.append("<p>No warnings; the self-check of the figures' invariants passed.</p>")
    return "<div class='lead'>" + "".join(parts) + "</div>"


def _candidates_table(r: Mapping[str, Any], recorded: bool) -> Table | None:
    cands = _get(r, "summary", "candidates")
    if not cands:
        return None
    rec = _get(r, "summary", "recommended", "name")
    rows = []
    for name, c in cands.items():
        row = [name + (" (recommended)" if name == rec else ""), fmt(c.get("J_wc_P9"), "{:.4g}"),
               fmt(c.get("J_wc_P4"), "{:.4g}"), fmt(c.get("J_model"), "{:.4g}")]
        if not recorded:
            row += ["unstable" if c.get("stable_on_twin") is False else fmt(c.get("J_truth"), "{:.4g}"),
                    "yes" if c.get("stable_on_twin") else "NO"]
        row += [fmt(c.get("final_ratio_model"), "{:.3f}")]
        if not recorded:
            row += [fmt(c.get("final_ratio_twin"), "{:.3f}")]
        row += ["yes" if c.get("robustly_stable") else "no", "yes" if c.get("tracks") else "no",
                "yes" if c.get("eligible") else "no"]
        rows.append(tuple(row))
    head = ["controller", "J_WC(P9)", "J_WC(P4)", "J9 model"]
    if not recorded:
        head += ["J9 truth", "stable on twin"]
    head += ["z final/step model"] + ([] if recorded else ["z final/step twin"])
    head += ["robustly stable", "tracks z", "eligible"]
    return Table("Candidates: the rule of the recommendation", tuple(head), tuple(rows),
                 note="Rule: robustly stable on the validated set (finite J_WC on P9 or P4)"
                      + ("" if recorded else ", stable on the twin")
                      + ", z final value within 1 % of the step on the model"
                      + ("" if recorded else " and on the twin")
                      + "; among those the smallest J_WC(P9). inf: not robustly stable.")


def summary_section(r: Mapping[str, Any]) -> Section:
    """Render the summary: the candidates of the recommendation and the headline figures.

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    Section
        The summary.
    """
    recorded = is_recorded(r)
    s = Section("Summary: " + ("the thesis's headline figures on recorded data" if recorded
                               else "the thesis's headline figures on the twin"))
    cand = _candidates_table(r, recorded)
    if cand is not None:
        s.table(cand)
    rows = [("identified model order", THESIS["order"], _get(r, "identification", "order")),
            ("J9(K4_NP)/J9(K9_NP), identified model", THESIS["ratio_nominal"],
             _get(r, "nominal", "ratio_model"))]
    if not recorded:
        rows += [("J9(K4_NP)/J9(K9_NP), twin's exact FRF", "-", _get(r, "nominal", "ratio_truth")),
                 ("J9(truth, K9_NP) / best achievable", "-",
                  _get(r, "nominal", "J9_truth_K9_NP_over_best"))]
    rows += [("J9(K4_NP)/J9(K9_NP), FEM model", "-", _get(r, "fem_design", "ratio_model")),
             ("K_exp phase margin [deg]", THESIS["margins"]["phase_margin_deg"],
              _get(r, "kexp", "margins", "phase_margin_deg"))]
    if not recorded:
        rows.append(("FRF max rel. error vs truth (<= 400 Hz)", "-",
                     _get(r, "frf", "max_rel_error_vs_truth")))
    s.table(Table("Headline figures", ("quantity", "thesis", "this run"),
                  tuple((a, fmt(b), fmt(c, "{:.4g}")) for a, b, c in rows)))
    if recorded:
        s.text("Recorded data: the controllers are designed and graded on the model identified from "
               "the records and on its validated model set; there is no exact FRF to grade them on "
               "and no plant to run a new controller on, so every performance figure is a "
               "prediction, and the worst case J_WC is the guarantee that holds if the plant lies "
               "in the validated set.")
    else:
        s.text("Ratios carry over from the thesis's beam to the twin; absolute values do not (the "
               "twin's units, damping and noise differ). The twin's exact FRF is the truth the "
               "thesis never had: every controller is graded on it as well as on the model it was "
               "designed for (no J on the truth for a loop that is unstable on the twin).")
    warns = run_warnings(r)
    for w in warns:
        s.blocks.append(f"<p class='warn'>{html.escape(w)}</p>")
    return s
