"""The report's first screen, the recorded-data wording, the controllers' status files.

References: issue 18 item 3 (the first screen names the recommended controller, its guarantee,
its measured or predicted performance and the headline ratios against the thesis: 4.16, 4.55,
6.48; recorded runs say "recorded data" and make no twin-only claim); item 4 (exported files
carry their status, unstable-on-the-twin ones with a warning).
"""

import html as html_lib
import json

import control
import numpy as np
import scipy.io
from report_results_factory import recorded_results, twin_results

from inferctl.report.build import build_report
from inferctl.report.export import export_controllers
from inferctl.report.export_status import controller_status
from inferctl.report.summary import lead_html

TWIN_ONLY = ("twin's exact FRF", "measured on the twin", "coverage of the truth", "on the twin")


def test_lead_names_the_answer_and_the_headline():
    html = html_lib.unescape(lead_html(twin_results()))
    assert "Deploy K9_RP_dc" in html
    assert "controllers/K9_RP_dc_robust.json" in html
    for text in ("guaranteed worst case J_WC(P9)", "9.02", "J9 measured on the twin's exact FRF",
                 "8.88",
                 "4.16", "4.55", "6.48", "3.94", "3.31", "inf (K9_NP not robustly stable)",
                 "99.5 % / 99.3 %", "holds", "No warnings"):
        assert text in html, text


def test_lead_lists_warnings_and_the_caveat():
    r = twin_results()
    r["robust"]["J"]["K_exp"]["J_wc"]["P9"] = 100.0  # a planted contradiction
    r["summary"]["recommended"]["caveat"] = "no controller tracks z"
    html = html_lib.unescape(lead_html(r))
    assert "(with a caveat)" in html and "recommendation: no controller tracks z" in html
    assert "self-check: jwc_ge_j" in html
    r["invariants"] = [{"code": "noise_le_total", "message": "BLA z"}]  # stored by the run: used as is
    assert "self-check: noise_le_total: BLA z" in lead_html(r)


def test_recorded_run_says_so_and_claims_nothing_of_the_twin():
    r = recorded_results()
    html = html_lib.unescape(lead_html(r))
    assert "recorded data" in html.lower()
    assert "J9 predicted on the identified model" in html
    assert not any(t in html for t in TWIN_ONLY), [t for t in TWIN_ONLY if t in html]
    doc = html_lib.unescape(build_report(r, []))
    title = doc.split("<title>")[1].split("</title>")[0]
    assert title.endswith("on recorded data")
    assert "graded on it" not in doc and "twin's exact FRF" not in doc
    assert "on the beam twin" in build_report(twin_results(), []).split("</title>")[0]


def _K(n_in: int) -> control.StateSpace:
    return control.ss([[0.5]], [[1.0] * n_in], [[1.0]], [[0.1] * n_in], 1e-3)


def test_exported_files_carry_their_status(tmp_path):
    r = twin_results()
    r["robust"]["reduction"] = {"K9_RP": {"order": 16, "full_order": 93}}
    ctrls = {"K9_RP_dc_robust": _K(2), "K9_RP_robust": _K(2), "K4_NP_fem": _K(1),
             "K_exp_identified": _K(1), "K9_best_twin": _K(2)}
    paths = export_controllers(ctrls, tmp_path, results=r)
    assert paths[-1].name == "README.md"
    d = json.loads((tmp_path / "K9_RP_dc_robust.json").read_text())
    assert d["recommended"] is True and d["status"][0] == "RECOMMENDED" and d["warning"] is None
    bad = json.loads((tmp_path / "K4_NP_fem.json").read_text())
    assert "UNSTABLE ON THE TWIN" in bad["warning"] and "DO NOT DEPLOY" in bad["warning"]
    assert not any("J_WC" in s for s in bad["status"])  # a FEM design is not the graded K4_NP
    h = (tmp_path / "K4_NP_fem.h").read_text()
    assert "#warning" in h and "UNSTABLE ON THE TWIN" in h.split("*/")[0]
    assert "#warning" not in (tmp_path / "K9_RP_dc_robust.h").read_text()
    m = scipy.io.loadmat(tmp_path / "K4_NP_fem.mat")
    assert "UNSTABLE" in str(m["warning"]) and "UNSTABLE" in str(m["status"])
    k9 = json.loads((tmp_path / "K9_RP_robust.json").read_text())
    assert any("reduced order available: K9_RP_red_robust (order 16 of 93)" in s for s in k9["status"])
    best = json.loads((tmp_path / "K9_best_twin.json").read_text())
    assert any("reference only" in s for s in best["status"])
    readme = (tmp_path / "README.md").read_text()
    assert "**Deploy: `controllers/K9_RP_dc_robust.json`**" in readme
    assert "**WARNING: K4_NP_fem is UNSTABLE ON THE TWIN" in readme
    for stem in ctrls:
        assert f"| `{stem}` |" in readme
    # the state space is unchanged by the status
    np.testing.assert_array_equal(np.asarray(d["A"]), [[0.5]])


def test_without_results_the_files_are_as_before(tmp_path):
    export_controllers({"K": _K(1)}, tmp_path)
    d = json.loads((tmp_path / "K.json").read_text())
    assert "status" not in d and not (tmp_path / "README.md").exists()


def test_status_on_recorded_data():
    st = controller_status(recorded_results(), ["K9_RP_dc_robust", "K4_NP_identified"])
    assert st["K9_RP_dc_robust"]["recommended"]
    assert "recorded data: no twin to run it on" in st["K4_NP_identified"]["status"]
    assert st["K4_NP_identified"]["warning"] is None
