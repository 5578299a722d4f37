"""Stage ``mimo_comparison``: what an extra actuator buys, on the twin's truth (issue 20, item 6).

With ``[mimo] compare = true`` the MIMO run also compares the thesis's SISO loop, the 2x2 loop
``a1, a3 / s1, s3`` and the over-actuated loop ``a1, a2, a3 / s1, s3`` under one ``z``
specification on the run's twin: :func:`~inferctl.robust.mimo_compare.compare_configurations`
(experiments, identification, validated set, ``K9_NP``/``K4_NP``, skewed-mu D-K
``K9_RP``/``K4_RP`` per configuration, graded on the twin's exact linear model; method and
figure of merit in docs/mimo.md).  It runs on a plant with a truth only (``truth_only``): the
comparison grades on the truth.  It takes about six minutes on two cores, so it is off by
default and on in ``examples/over_actuated.toml``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from inferctl.pipeline import mimo_keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import MimoSection
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.report.document import Section
from inferctl.report.sections_mimo_compare import mimo_compare_section
from inferctl.robust.mimo_compare import compare_configurations
from inferctl.robust.mimo_compare_types import ActuatorComparison

__all__: list[str] = []

#: The configurations compared (issue 20 item 6: (a), (b), (c)).
CONFIGURATIONS = ("siso", "a1_a3", "over_actuated")


@dataclass(frozen=True)
class MimoComparisonStage:
    """The comparison, or ``None`` when ``[mimo] compare`` is off.

    Attributes
    ----------
    comparison : ActuatorComparison or None
        Per configuration: the designs graded on the truth, the bandwidth scan, the mode shapes.
    """

    comparison: ActuatorComparison | None


def compute_mimo_comparison(inp: StageInputs) -> MimoComparisonStage:
    """Compare the three configurations on the run's twin (``[mimo] compare``).

    Parameters
    ----------
    inp : StageInputs
        Needs ``mimo_plant`` (its truth: the twin); reads ``[mimo] compare``.

    Returns
    -------
    MimoComparisonStage
    """
    if not inp.section(MimoSection).compare:
        return MimoComparisonStage(None)
    pl = inp.get(mimo_keys.MIMO_PLANT)
    if pl.truth is None:  # truth_only: not run without a truth
        raise RuntimeError("mimo_comparison runs on a plant with a truth only")
    inp.progress(0.0, 1.0)
    comp = compare_configurations(pl.truth.twin, CONFIGURATIONS)
    inp.progress(1.0, 1.0)
    return MimoComparisonStage(comp)


def mimo_comparison_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``mimo_comparison`` section of ``results.json`` (the comparison's own JSON)."""
    st = mimo_keys.MIMO_COMPARISON.of(out)
    if st.comparison is None:
        return {"mimo_comparison": {"computed": False,
                                    "note": "[mimo] compare = false: the comparison of the "
                                            "configurations was not run"}}
    return {"mimo_comparison": {"computed": True, **json.loads(st.comparison.to_json())}}


def mimo_comparison_section(r: Mapping[str, Any]) -> Section:
    """Render the comparison from ``results.json`` (a note when it was not run)."""
    d = dict(r["mimo_comparison"])
    if not d.pop("computed", False):
        s = Section("What an extra actuator buys (issue 20, thesis Sec. 8.2)")
        s.text(str(d.get("note", "not computed")))
        return s
    return mimo_compare_section(d)


MIMO_COMPARISON = Stage(
    name="mimo_comparison", version="1", label="SISO / 2x2 / over-actuated compared on the truth",
    thesis="Sec. 8.2", what="the thesis's loop, a1, a3 / s1, s3 and a1, a2, a3 / s1, s3 under one z "
    "specification, every design graded on the twin's truth (with [mimo] compare = true)",
    needs=("mimo_plant",), config=("mimo",), compute=compute_mimo_comparison,
    results=mimo_comparison_results, report=mimo_comparison_section, truth_only=True)
