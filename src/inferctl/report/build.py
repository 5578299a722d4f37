"""The run report: a summary, one section per stage of the graph, and the run's facts.

:func:`build_report` only renders: each section function reads the ``results`` dict the stages
wrote (their numbers and the data of every figure, ``results["figures"]``, frequencies in Hz).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from inferctl.report.common import THESIS, fmt
from inferctl.report.document import Section, Table, build_html

__all__ = ["build_report", "run_section", "summary_section"]

#: A section renderer: ``render(results) -> Section``.
SectionRenderer = Callable[[Mapping[str, Any]], Section]


def _get(r: Mapping[str, Any], *path: str) -> Any:
    """``r[path[0]][path[1]]...`` or ``None`` when a stage did not run."""
    cur: Any = r
    for p in path:
        if not isinstance(cur, Mapping) or p not in cur:
            return None
        cur = cur[p]
    return cur


def summary_section(r: Mapping[str, Any]) -> Section:
    """Render the thesis's headline figures against this run's (rows of stages that ran).

    Parameters
    ----------
    r : Mapping
        The results dict.

    Returns
    -------
    Section
        The summary.
    """
    s = Section("Summary: the thesis's headline figures on the twin")
    rows = (
        ("identified model order", THESIS["order"], _get(r, "identification", "order")),
        ("J9(K4_NP)/J9(K9_NP), identified model", THESIS["ratio_nominal"],
         _get(r, "nominal", "ratio_model")),
        ("J9(K4_NP)/J9(K9_NP), twin's exact FRF", "-", _get(r, "nominal", "ratio_truth")),
        ("J9(K4_NP)/J9(K9_NP), FEM model", "-", _get(r, "fem_design", "ratio_model")),
        ("J9(truth, K9_NP) / best achievable", "-", _get(r, "nominal", "J9_truth_K9_NP_over_best")),
        ("K_exp phase margin [deg]", THESIS["margins"]["phase_margin_deg"],
         _get(r, "kexp", "margins", "phase_margin_deg")),
        ("FRF max rel. error vs truth (<= 400 Hz)", "-", _get(r, "frf", "max_rel_error_vs_truth")),
    )
    s.table(Table("Headline figures", ("quantity", "thesis", "this run"),
                  tuple((a, fmt(b), fmt(c, "{:.4g}")) for a, b, c in rows)))
    s.text(
        "Ratios carry over from the thesis's beam to the twin; absolute values do not (the twin's "
        "units, damping and noise differ). The twin's exact FRF is the truth the thesis never had: "
        "every controller is graded on it as well as on the model it was designed for."
    )
    return s


def run_section(r: Mapping[str, Any]) -> Section:
    """Stage timings, cache use and versions.

    Parameters
    ----------
    r : Mapping
        The results dict (reads ``run`` and ``stages``).

    Returns
    -------
    Section
        The section.
    """
    s = Section("Run")
    run = r.get("run", {})
    sources = run.get("stage_sources", {})
    what = {"cached": "from the cache (time to load)", "computed": "computed",
            "interrupted": "interrupted", "failed": "failed"}
    rows = tuple((k, f"{v:.2f}", what.get(sources.get(k, ""), "computed"))
                 for k, v in run.get("timings_s", {}).items())
    s.table(Table("Stage timings [s]", ("stage", "time", "source"), rows))
    stages = ", ".join(st["name"] for st in r.get("stages", []))
    s.text(f"Stages run: {stages or 'none'}. Cache hits: {', '.join(run.get('cache_hits', [])) or 'none'}; "
           f"recomputed: {', '.join(run.get('cache_misses', [])) or 'none'}. "
           f"inferctl {run.get('version', '')}, Python {run.get('python', '')} on "
           f"{run.get('machine', '')}.")
    return s


def build_report(results: Mapping[str, Any], sections: Sequence[SectionRenderer]) -> str:
    """Render the HTML report: summary, the given stage sections in order, the run.

    Parameters
    ----------
    results : Mapping
        The results dict of the run (``config``, the stages' sections, ``figures``, ``run``).
    sections : sequence of callable
        Section renderers of the stages that ran (``Stage.report``), in graph order.

    Returns
    -------
    str
        The self-contained HTML document.
    """
    body = [summary_section(results), *(render(results) for render in sections),
            run_section(results)]
    seed = _get(results, "config", "seed")
    run_id = _get(results, "run", "run_id")
    ident = f", run {run_id}" if run_id else ""
    return build_html(
        "inferctl: identification for robust inferential control on the beam twin",
        body,
        meta=f"Seed {seed}{ident}. Method of Grassens (2010), TU/e. Frequencies in Hz.",
    )
