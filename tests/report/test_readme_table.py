"""The README's "Latest results" table is the one rendered from the stored reference results.

Reference: ``tests/reference/default_run.json`` is the subset of a default run's
``results.json`` that the table reads (``inferctl.report.readme.reference_subset``); the README
block must equal ``results_table_markdown`` of it, so a README edited by hand, or results
regenerated without the README, fail here.  Regenerate both with
``python -m inferctl.report.readme OUT/results.json``.
"""

import json
import math
import re
from pathlib import Path

from inferctl.report.readme import reference_subset, results_table_markdown

ROOT = Path(__file__).resolve().parents[2]


def test_readme_results_table_is_rendered_from_the_reference_results():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- results:begin -->\n(.*?)\n<!-- results:end -->", text, re.S)
    assert m is not None, "README.md lacks the <!-- results:begin/end --> markers"
    ref = json.loads((ROOT / "tests" / "reference" / "default_run.json").read_text(encoding="utf-8"))
    fix = "regenerate: python -m inferctl.report.readme OUT/results.json"
    assert m.group(1) == results_table_markdown(ref), fix


def test_a_changed_number_changes_the_table():
    ref = json.loads((ROOT / "tests" / "reference" / "default_run.json").read_text(encoding="utf-8"))
    before = results_table_markdown(ref)
    ref["nominal"]["ratio_model"] = 99.0
    assert results_table_markdown(ref) != before
    assert "| 99 /" in results_table_markdown(ref)


def test_subset_keeps_what_the_table_reads():
    ref = json.loads((ROOT / "tests" / "reference" / "default_run.json").read_text(encoding="utf-8"))
    assert results_table_markdown(reference_subset(ref)) == results_table_markdown(ref)
    assert all(math.isfinite(float(x)) for x in ref["twin"]["modes_hz"])


def test_readme_spread_table_is_the_stored_one():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- spread:begin -->\n(.*?)\n<!-- spread:end -->", text, re.S)
    assert m is not None, "README.md lacks the <!-- spread:begin/end --> markers"
    stored = (ROOT / "tests" / "reference" / "spread.md").read_text(encoding="utf-8").rstrip("\n")
    assert m.group(1) == stored, "regenerate: python -m inferctl.report.readme RESULTS LABEL=RESULTS ..."
