"""The sweep's page (issue 18 item 5): robust columns, categorical axes, a table that scrolls."""

import math

from report_results_factory import twin_results

from inferctl.pipeline.sweep_report import _html, robust_row, sweep_figure, table_columns
from inferctl.pipeline.sweep_spec import sweep_from_dict


def _rows():
    base = {"status": "ok", "ratio_truth": 3.8, "j9_over_best": 1.05, "order": 13.0,
            "jwc_p9_K9_RP": 8.5, "ratio_wc": 3.3, "coverage_z": 0.993}
    return [{**base, "name": f"seed={s}", "seed": s, "ratio_wc": 19.31 + 1e-4 * s}
            for s in (1, 2, 2010)]


def test_robust_row_from_results():
    r = twin_results()
    r["invariants"] = []
    row = robust_row(r)
    assert row["recommended"] == "K9_RP_dc" and row["guarantee_holds"] is True
    assert row["jwc_p9_K9_RP"] == 8.53 and math.isclose(row["ratio_wc"], 28.2 / 8.53)
    assert math.isnan(row["ratio_wc_np"]) and row["coverage_z"] == 0.993
    assert row["n_invariant_violations"] == 0.0
    assert math.isnan(robust_row({})["jwc_p9_K9_RP"])


def test_seed_axis_is_categorical_and_without_offset():
    fig = sweep_figure("seed", _rows())
    for ax in fig.axes:
        assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "2010"]
        assert list(ax.get_xticks()) == [0, 1, 2]
        fig.canvas.draw()
        assert ax.yaxis.get_major_formatter().get_offset() == ""  # no "+1.931e1"
    names = sweep_figure("name", _rows())
    assert [t.get_text() for t in names.axes[0].get_xticklabels()] == ["seed=1", "seed=2", "seed=2010"]


def test_page_has_the_robust_columns_and_a_scrolling_table():
    spec = sweep_from_dict({"sweep": {"seeds": [1, 2, 2010]}})
    rows = _rows()
    cols = table_columns(spec, rows)
    for c in ("recommended", "jwc_p9_K9_RP", "ratio_wc", "ratio_wc_np", "guarantee_holds",
              "coverage_u", "coverage_z"):
        assert c in cols
    page = _html(spec, cols, rows)
    assert "<div class='wide'><table>" in page and "overflow-x:auto" in page
