"""Report section: what an extra actuator buys, measured on the twin's truth (issue 20 item 6).

Reads only the JSON of :meth:`inferctl.robust.mimo_compare_types.ActuatorComparison.to_json`
(parsed, e.g. ``results["mimo_compare"]``): the comparison table (one row per configuration and
controller), the bandwidth scan and the figure of merit. Red lines name a failed guarantee
``J(truth) > J_WC`` and a configuration where the truth leaves the validated set on more than
3 % of the lines.
"""

from __future__ import annotations

import html
import json
from collections.abc import Mapping
from typing import Any

from inferctl.report.document import Section, Table
from inferctl.robust.mimo_compare_types import ActuatorComparison, comparison_rows

__all__ = ["mimo_compare_section"]

_RED = '<p style="color:#c00000;font-weight:bold">{}</p>'


def mimo_compare_section(data: Mapping[str, Any]) -> Section:
    """Render the actuator comparison from its JSON (module docstring).

    Parameters
    ----------
    data : Mapping
        ``json.loads(ActuatorComparison.to_json())``.

    Returns
    -------
    Section
        The section.

    Raises
    ------
    DataError
        If ``data`` is not an actuator comparison.
    """
    comp = ActuatorComparison.from_json(json.dumps(dict(data)))
    sp = comp.spec
    s = Section("What an extra actuator buys (issue 20, thesis Sec. 8.2)")
    s.text("The same z specification for every configuration: crossover target "
           f"{sp.bandwidth_hz:g} Hz, Tr at {sp.tr_fb_hz:g} Hz, beta1 = {sp.beta1:g}, "
           f"beta2 = {sp.beta2:g}, alpha = {sp.alpha:g}; z = s2 unmeasured. Common figure of "
           f"merit: {comp.figure_of_merit}. The step is {1e6 * sp.step_m:g} um at "
           f"{sp.t_step_s:g} s, z at {sp.t_end_s:g} s as a fraction of the step without ('raw') "
           "and with the DC prefilter. J (own) is each configuration's own criterion (J9, J4 "
           "for K4): a different criterion per configuration, not compared across them.")
    for c in comp.configurations:
        for d in c.designs:
            if d.guarantee is False:
                s.blocks.append(_RED.format(html.escape(
                    f"{c.name}: J(truth, {d.name}) > J_WC = {d.J_wc:.4g}: the guarantee fails")))
        if c.truth_in_set < 0.97:
            s.blocks.append(_RED.format(html.escape(
                f"{c.name}: the truth is inside the overbounds on {100 * c.truth_in_set:.1f} % "
                "of the lines only (< 97 %)")))
    head, rows = comparison_rows(comp)
    s.table(Table("Configurations on the twin's truth", head, tuple(rows),
                  note="'best': K9 designed on the twin's own exact linear model; K9_NP, K4_NP: "
                       "on the identified model; K9_RP: skewed-mu D-K on the validated set. "
                       "J_WC '-' = not graded, 'inf' = not robustly stable, '(!)' = the "
                       "guarantee fails on the analysis grid, '*' = the exact J(truth) (all "
                       "frequencies) exceeds the grid J_WC."))
    scan_rows = tuple(
        (c.name, f"{p.bandwidth_hz:g}", f"{p.gamma_model:.4g}", f"{p.J_truth:.4g}",
         f"{p.J_wc:.4g}", "-" if p.J_wc_rp != p.J_wc_rp else f"{p.J_wc_rp:.4g}")
        for c in comp.configurations for p in c.scan)
    s.table(Table("Bandwidth scan: K9_NP on the identified model at each crossover target",
                  ("configuration", "f_c (Hz)", "gamma model", "J9 truth", "J_WC(K9_NP)",
                   "J_WC(K9_RP)"), scan_rows,
                  note="The highest f_c with finite J_WC(K9_NP) is a crossover at which a "
                       "robust design certainly exists (robust analysis, not a D-K per f_c)."))
    head3 = ("configuration", "model order", "removed Nyquist poles", "controller poles removed",
             "truth in set", "time (s)")
    s.table(Table("Identification and set", head3,
                  tuple((c.name, str(c.model_order),
                         ", ".join(f"{z:.7f}" for z in c.removed_poles) or "none",
                         ", ".join(f"{n} {k}" for n, k in c.controller_poles_removed if k)
                         or "none",
                         f"{100 * c.truth_in_set:.1f} %", f"{c.time_s:.0f}")
                        for c in comp.configurations)))
    return s
