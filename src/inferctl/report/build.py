"""The run report: the answer first, a summary, one section per stage, and the run's facts.

The answer (:func:`~inferctl.report.summary.lead_html`): the controller to deploy, its
guarantee, the headline ratios, the warnings.  A run on recorded data says so in the title.

:func:`build_report` only renders: each section function reads the ``results`` dict the stages
wrote (their numbers and the data of every figure, ``results["figures"]``, frequencies in Hz).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from inferctl._paths import get_path as _get
from inferctl.report.document import Section, Table, build_html
from inferctl.report.sections_mimo import mimo_summary_section
from inferctl.report.summary import is_recorded, lead_html, summary_section

__all__ = ["build_report", "run_section", "summary_section"]

#: A section renderer: ``render(results) -> Section``.
SectionRenderer = Callable[[Mapping[str, Any]], Section]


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
    mimo = "mimo_plant" in results  # the MIMO graph (issue 20): its own summary, no SISO lead
    body = [mimo_summary_section(results) if mimo else summary_section(results),
            *(render(results) for render in sections), run_section(results)]
    seed = _get(results, "config", "seed")
    run_id = _get(results, "run", "run_id")
    ident = f", run {run_id}" if run_id else ""
    recorded = is_recorded(results) or (mimo and _get(results, "mimo_plant", "kind") == "recorded")
    where = "recorded data" if recorded else "the beam twin"
    data = " Recorded data: no truth, no twin runs; performance is predicted on the model." \
        if recorded else ""
    return build_html(
        f"inferctl: identification for robust inferential control on {where}",
        body,
        meta=f"Seed {seed}{ident}. Method of Grassens (2010), TU/e. Frequencies in Hz.{data}",
        lead="" if mimo else lead_html(results),
    )
