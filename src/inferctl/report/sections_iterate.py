"""Report of the iteration of identification and control (issue 21): table and figure per step.

Reads only ``iteration.json``'s document (:func:`inferctl.pipeline.iterate.write_iteration`):
per step ``J`` on the model (eq. 3.14), the guaranteed ``J_WC`` (Def. 7.1), ``J(truth)`` and its
ratio to the best achievable on the twin, the guarantee, the coverage of the consistent set and
of the overbounds, the median overbounds (the set's size) and the ``z`` step metrics.
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from inferctl.report.common import fmt
from inferctl.report.document import Section, Table, build_html

__all__ = ["iteration_figure", "iteration_html", "iteration_section"]


def _col(steps: list[Mapping[str, Any]], key: str) -> np.ndarray:
    return np.array([np.nan if s.get(key) is None else float(s[key]) for s in steps])


def iteration_figure(steps: list[Mapping[str, Any]]) -> Figure:
    """Draw ``J``, ``J_WC``, ``J(truth)`` and ``J(truth)/best`` against the step.

    Parameters
    ----------
    steps : list of Mapping
        ``iteration.json``'s ``steps``.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: the criteria, and the ratio to the best achievable with the coverage.
    """
    k = np.array([int(s["step"]) for s in steps])
    fig = Figure(figsize=(9.0, 3.4))
    a1, a2 = fig.subplots(1, 2)
    for key, label, style in (("J_model", "J on the model", "o-"), ("J_wc", "J_WC (guaranteed)", "s-"),
                              ("J_truth", "J(truth)", "^-"), ("J_best", "best achievable", "k--")):
        a1.plot(k, _col(steps, key), style, label=label, lw=1.2)
    a1.set_xlabel("step k")
    a1.set_ylabel("J9 [-]")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a2.plot(k, _col(steps, "ratio_best"), "o-", label="J(truth)/best", lw=1.2)
    a2.axhline(1.01, color="0.5", ls=":", lw=1.0, label="goal 1.01")
    a2.set_xlabel("step k")
    a2.set_ylabel("J(truth) / best [-]")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    for a in (a1, a2):
        a.set_xticks(k)
    fig.tight_layout()
    return fig


def iteration_section(doc: Mapping[str, Any]) -> Section:
    """Render the iteration's table, stop reason and figure.

    Parameters
    ----------
    doc : Mapping
        ``iteration.json``'s document.

    Returns
    -------
    Section
        The section.
    """
    steps = list(doc["steps"])
    s = Section("Iterative identification and control (thesis Sec. 4.1, issue 21)")
    s.text(
        f"Step k runs the experiments with K^(k-1) in the loop (step 0: K_exp of eq. 4.19), "
        f"identifies with it (eq. 4.4), validates and designs K^k = {doc['options']['controller']}. "
        f"Stop: {doc['stop_reason']}. Returned: K^{doc['best_step']} ({doc.get('controller')}).")
    rows = tuple((
        str(r["step"]), r["in_loop"], fmt(r["J_model"], "{:.5g}"), fmt(r["J_wc"], "{:.5g}"),
        fmt(r["J_truth"], "{:.5g}"), fmt(r["ratio_best"], "{:.4f}"),
        "-" if r["guarantee_holds"] is None else ("yes" if r["guarantee_holds"] else "NO"),
        f"{fmt(r['coverage_consistent_u'], '{:.3f}')} / {fmt(r['coverage_consistent_z'], '{:.3f}')}",
        f"{fmt(r['coverage_overbound_u'], '{:.3f}')} / {fmt(r['coverage_overbound_z'], '{:.3f}')}",
        f"{fmt(r['overbound_median_u'], '{:.3g}')} / {fmt(r['overbound_median_z'], '{:.3g}')}",
        fmt(r["z_overshoot_pct"], "{:.3g}"), fmt(r["z_settling_time_s"], "{:.3g}"),
        fmt(r["total_s"], "{:.0f}")) for r in steps)
    s.table(Table("Per step: the designed controller K^k on the model, the validated set and the truth",
                  ("k", "in the loop", "J model", "J_WC", "J(truth)", "J(truth)/best", "J(truth) <= J_WC",
                   "consistent set coverage u / z", "overbound coverage u / z",
                   "median overbound u / z", "z overshoot %", "z settling s", "time s"), rows))
    s.figure("Fig. it.1", "The criteria and the ratio to the best achievable against the step.",
             iteration_figure(steps))
    return s


def iteration_html(doc: Mapping[str, Any]) -> str:
    """Return the HTML page of the iteration (``OUT/iteration.html``).

    Parameters
    ----------
    doc : Mapping
        ``iteration.json``'s document.

    Returns
    -------
    str
        The document.
    """
    return build_html("inferctl iterate", [iteration_section(doc)] if doc["steps"] else [],
                      meta=html.escape(f"{len(doc['steps'])} step(s); step folders OUT/step_k"))
