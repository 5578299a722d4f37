"""The actuator-comparison report section renders from the comparison's JSON alone (issue 20 item 6).

Reference: a constructed comparison (numbers chosen, not computed); the section must show every
configuration and controller row, the scan, and a red line exactly where the guarantee fails or
the truth leaves the set on more than 3 % of the lines.
"""

from __future__ import annotations

import json
import math

from inferctl.report.sections_mimo_compare import mimo_compare_section
from inferctl.robust.mimo_compare_types import (
    ActuatorComparison,
    CompareSpec,
    ConfigurationResult,
    DesignFigures,
    ScanPoint,
)


def _d(name: str, wc: float, guarantee: bool | None) -> DesignFigures:
    return DesignFigures(name, 3.4, 3.6, 2.3, wc, wc * 0.99, guarantee, guarantee, 2.6, 0.38,
                         1.0, 1.0, 23.0, 9.8e-3, 0.18, (3.9, 2.8, 1.6), (0.17, 0.22, 0.17), 1e-3,
                         (0.9999, 0.0))


def _comp(guarantee: bool, inside: float) -> ActuatorComparison:
    conf = ConfigurationResult(
        "a1_a3", ("a1", "a3"), ("s1", "s3"), ("s2",), 18, (), 64,
        (_d("best", math.nan, None), _d("K9_NP", 7.25, True), _d("K9_RP", 6.0, guarantee)),
        (ScanPoint(60.0, 3.9, 4.3, 7.25), ScanPoint(80.0, 4.5, 5.0, math.inf)), 60.0, inside,
        40.0)
    return ActuatorComparison(CompareSpec(), (conf,))


def test_section_from_json():
    s = mimo_compare_section(json.loads(_comp(True, 1.0).to_json()))
    page = "".join(s.blocks)
    assert "(b) a1, a3 / s1, s3" in page and "K9_RP" in page and "best" in page
    assert "color:#c00000" not in page
    assert page.count("<tr>") == 3 + 1 + 2 + 1 + 1 + 1  # rows + headers of the three tables


def test_section_flags_a_failed_guarantee_and_a_small_coverage():
    page = "".join(mimo_compare_section(json.loads(_comp(False, 0.9).to_json())).blocks)
    assert "the guarantee fails" in page and "90.0 % of the lines only" in page
