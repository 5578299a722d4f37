"""End-to-end: the ``robust`` stage (thesis Ch. 7) in the main job, on a short run.

References: issue 9 item 8 (the keys of ``results["robust"]``); Def. 7.1 / Sec. 7.2 (the set
contains its nominal model, ``Delta = 0``, so ``J_WC(P, K) >= J(P_CR, K)`` up to the
analysis grid, which is coarser than the nominal criterion's own evaluation: tolerance 0.5 %);
Sec. 7.2 (``J(P0, K) <= J_WC(P, K)`` whenever the truth is in the set: the guarantee fields are
this comparison); the thesis's ratios ``ratio_wc = J_WC(P9, K4_RP) / J_WC(P9, K9_RP)`` and
``ratio_wc_np = J_WC(P9, K9_NP) / J_WC(P9, K9_RP)`` (Table 7.1: 4.55, 6.48) as defined there;
dk.py's contract that the kept peak never increases with the iterations.
"""

import itertools
import json
import math

import pytest

from helpers.shared_cache import shared_out
from inferctl.errors import DataError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
    "robust": {"dk_max_iter": 2, "dscale_max_order": 2, "n_freq": 40, "reduce": False},
}
ROBUST_KEYS = {"controllers", "J", "table_7_1", "ratio_wc", "ratio_wc_np", "guarantee",
               "guarantee_holds", "conservatism", "dk", "worst_case", "reduction",
               "stable_on_twin", "steps_model", "steps_twin", "warnings", "stage_timings_s"}
NAMES = ("K_exp", "K4_NP", "K9_NP", "K4_RP", "K9_RP", "K9_RP_dc")


pytestmark = pytest.mark.slow  # one short main job (~60 s unloaded) shared by the tests below


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    with shared_out(tmp_path_factory, "robust") as out:  # the session's short run, computed once
        res = run_pipeline(load_config(overrides=SHORT), out, progress=False)
    return out, res, json.loads((out / "results.json").read_text())


def _inf(x):
    return math.inf if x is None else x  # strict JSON writes inf as null


def test_results_have_the_robust_section_of_issue_9(run):
    out, res, r = run
    assert res.stages[-1] == "robust"
    rb = r["robust"]
    assert set(rb) >= ROBUST_KEYS
    assert set(NAMES) <= set(rb["J"])
    for name in NAMES:
        assert set(rb["J"][name]) == {"J_model", "J_wc", "J_truth", "J_wc_grid"}
        for pset in ("P4", "P9"):  # the refinement near the peaks never lowers J_WC
            grid = rb["J"][name]["J_wc_grid"][pset]
            if grid is not None:
                assert _inf(rb["J"][name]["J_wc"][pset]) >= grid
    assert [row[0] for row in rb["table_7_1"]][:5] == ["K_exp", "K4_NP", "K9_NP", "K4_RP", "K9_RP"]
    wc = {n: _inf(rb["J"][n]["J_wc"]["P9"]) for n in NAMES}
    for key, num in (("ratio_wc", "K4_RP"), ("ratio_wc_np", "K9_NP")):
        if math.isfinite(wc[num]):
            assert rb[key] == pytest.approx(wc[num] / wc["K9_RP"], rel=1e-12)
        else:  # not robustly stable on the set: no ratio (K9_NP on this short run's set)
            assert rb[key] is None
    assert rb["conservatism"] == pytest.approx(wc["K9_RP"] / rb["J"]["K9_RP"]["J_truth"]["J9"],
                                               rel=1e-12)
    for key in ("K4_RP", "K9_RP"):
        d = rb["dk"][key]
        assert 1 <= d["iterations"] <= SHORT["robust"]["dk_max_iter"] + 1
        assert d["stop_reason"]
        best = d["best_peak_per_iteration"]
        assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(best))
        assert len(d["mu_peak_per_iteration"]) == d["iterations"] == len(d["dscale_orders"])
        assert all(o <= SHORT["robust"]["dscale_max_order"] for x in d["dscale_orders"] for o in x)
    assert set(r["figures"]) >= {"fig7_1", "fig7_2", "fig7_3_7_4", "fig7_mu", "fig7_wc"}
    html = (out / "report.html").read_text()
    assert "Robust control (Ch. 7)" in html and "Table 7.1" in html
    for fig in ("Fig. 7.1", "Fig. 7.2", "Fig. 7.3"):
        assert f"<b>{fig}.</b>" in html, fig
    for name in ("K4_RP", "K9_RP", "K9_RP_dc"):
        assert (out / "controllers" / f"{name}_robust.json").is_file(), name


def test_worst_case_is_above_the_nominal_for_the_robust_controllers(run):
    rb = run[2]["robust"]
    for name in ("K4_RP", "K9_RP", "K9_RP_dc"):
        j = rb["J"][name]
        assert _inf(j["J_wc"]["P9"]) >= j["J_model"]["J9"] * (1 - 5e-3), name
        if j["J_model"]["J4"] is not None:
            assert _inf(j["J_wc"]["P4"]) >= j["J_model"]["J4"] * (1 - 5e-3), name
    # the robust designs minimize the worst case of their own criterion (Sec. 7.1) -- a result of
    # a converged D-K, not a theorem: this short run stops D-K after 2 iterations, and under
    # OPENBLAS_CORETYPE=Sandybridge its K9_RP came out at 1490 against K9_NP's 1426 on the short
    # run's large set (no safeguard keeps the nominal design yet; issue 16/21)
    for rp, np_, blk in (("K9_RP", "K9_NP", "P9"), ("K4_RP", "K4_NP", "P4")):
        if str(rb["dk"][rp]["stop_reason"]).startswith("converged"):
            assert rb["J"][rp]["J_wc"][blk] <= _inf(rb["J"][np_]["J_wc"][blk]), rp


def test_guarantee_fields_are_consistent(run):
    rb = run[2]["robust"]
    failed = []
    for name, g in rb["guarantee"].items():
        for pset, crit, row in (("P9", "J9", g), ("P4", "J4", g.get("P4"))):
            if row is None:
                continue
            jwc = _inf(row["J_wc"])
            assert jwc == _inf(rb["J"][name]["J_wc"][pset])
            assert row["stable_on_truth"] == rb["stable_on_twin"][name]
            assert row["applies"] == math.isfinite(jwc)
            if not row["applies"]:
                assert row["holds"] is None
                continue
            if row["stable_on_truth"]:
                assert row["J_truth"] == rb["J"][name]["J_truth"][crit]
                assert row["slack"] == pytest.approx(jwc - row["J_truth"], rel=1e-12)
                assert row["holds"] == (row["J_truth"] <= jwc)
            else:
                assert row["holds"] is False
            if not row["holds"]:
                failed.append(name)
    assert rb["guarantee_holds"] == (not failed)
    assert len(rb["warnings"]) >= len(set(failed))
    assert len(rb["warnings"]) == len(rb["twin_run_errors"]) + sum(
        "GUARANTEE FAILS" in w for w in rb["warnings"])


@pytest.mark.slow
def test_changing_a_robust_option_recomputes_only_the_robust_stage(run):
    out = run[0]
    cfg = load_config(overrides={**SHORT, "robust": {**SHORT["robust"], "dk_max_iter": 1}})
    res = run_pipeline(cfg, out, progress=False)
    assert set(res.cache_misses) == {"robust"}
    r = json.loads((out / "results.json").read_text())
    assert r["robust"]["dk"]["K9_RP"]["iterations"] <= 1  # dk_max_iter bounds the iterations


@pytest.mark.parametrize(("over", "match"), [
    ({"dk_max_iter": 0}, "robust.dk_max_iter"),
    ({"dscale_max_order": 9}, "robust.dscale_max_order"),
    ({"n_freq": 5}, "robust.n_freq"),
    ({"reduce_rel_tol": 1.5}, "robust.reduce_rel_tol"),
    ({"dk_rel_tol": 0.0}, "robust.dk_rel_tol"),
    ({"reduce": 1}, "robust.reduce"),
])
def test_bad_robust_options_name_the_key(over, match):
    with pytest.raises(DataError, match=match):
        load_config(overrides={"robust": over})
