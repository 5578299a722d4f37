"""The ``mimo_comparison`` stage's results and report from a comparison (issue 20 item 6).

Reference: a constructed comparison (numbers chosen, not computed, as in
``tests/report/test_sections_mimo_compare.py``): ``results.json`` must carry its JSON exactly
(round trip through ``ActuatorComparison.from_json``), and the report section must render it.
"""

from __future__ import annotations

import json
import math

from inferctl.pipeline.config import load_config
from inferctl.pipeline.stage_mimo_comparison import (
    MimoComparisonStage,
    mimo_comparison_results,
    mimo_comparison_section,
)
from inferctl.robust.mimo_compare_types import (
    ActuatorComparison,
    CompareSpec,
    ConfigurationResult,
    DesignFigures,
    ScanPoint,
)


def _comp() -> ActuatorComparison:
    d = DesignFigures("K9_NP", 3.4, 3.6, 2.3, 7.25, 7.2, True, True, 2.6, 0.38, 1.0, 1.0, 23.0,
                      9.8e-3, 0.18, (3.9, 2.8, 1.6), (0.17, 0.22, 0.17), 1e-3, (0.9999, 0.0))
    conf = ConfigurationResult("over_actuated", ("a1", "a2", "a3"), ("s1", "s3"), ("s2",), 21, (),
                               64, (d,), (ScanPoint(60.0, 3.9, 4.3, 7.25),
                                          ScanPoint(80.0, 4.5, 5.0, math.inf)), 60.0, 1.0, 40.0)
    return ActuatorComparison(CompareSpec(), (conf,))


def test_results_carry_the_comparison_json_and_the_section_renders():
    comp = _comp()
    cfg = load_config(overrides={"plant": {"channels": "over_actuated"}})
    res = mimo_comparison_results(cfg, {"mimo_comparison": MimoComparisonStage(comp)})
    d = res["mimo_comparison"]
    assert d["computed"] is True
    body = {k: v for k, v in d.items() if k != "computed"}
    back = ActuatorComparison.from_json(json.dumps(body))
    assert back.to_json() == comp.to_json()
    sec = mimo_comparison_section(res)
    html = " ".join(sec.blocks)
    assert sec.title.startswith("What an extra actuator buys")
    assert "over_actuated" in html and "7.25" in html


def test_not_computed_gives_a_note():
    cfg = load_config(overrides={"plant": {"channels": "over_actuated"}})
    res = mimo_comparison_results(cfg, {"mimo_comparison": MimoComparisonStage(None)})
    assert res["mimo_comparison"]["computed"] is False
    s = mimo_comparison_section(res)
    assert "compare = false" in " ".join(str(b) for b in s.blocks)
