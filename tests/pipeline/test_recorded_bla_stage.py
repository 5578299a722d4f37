"""The ``bla`` (detection) stage on the twin: results, shaping, report section (issue 10, 12).

Reference: the library (tests/experiment/test_bla.py and test_shaping.py check its numbers
against the linear twin and closed forms); here the stage must give the same BLA and the same
shaped excitation as calling the library with the stage's seeds and periods, the experiment
stage must run with that excitation, and the section must render its figures.
"""

import numpy as np

from inferctl.experiment.shaping import (
    AmplitudeShaping,
    distortion_ratio,
    run_realizations,
    shape_multisine,
)
from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import stages_until
from inferctl.pipeline.stage import StageInputs
from inferctl.pipeline.stage_bla import bla_results, bla_section
from inferctl.pipeline.stages import multisine_spec, seed_for
from inferctl.report.document import build_html

SHORT = {"experiment": {"duration_s": 160.0, "detection_duration_s": 160.0,
                        "n_transient_periods": 5, "n_realizations": 4}}


def test_bla_stage_matches_the_library_and_renders():
    cfg = load_config(overrides=SHORT)
    out = {}
    for st in stages_until("experiment"):
        out[st.name] = st.compute(StageInputs(cfg, {n: out[n] for n in st.needs}, lambda *a: None))
    det = out["bla"]
    assert det.bla.n_realizations == 4 and det.bla.n_periods == 35 and det.truth is not None
    twin, K = out["plant"].plant, out["kexp"].kexp.K_discrete
    base = multisine_spec(cfg, twin.ts_s).design(seed_for(cfg, "id_phases"))
    ref = run_realizations(twin, K, base, n_realizations=4, n_periods=40, n_transient=5,
                           phase_seed=seed_for(cfg, "bla_phases"),
                           noise_seed=seed_for(cfg, "bla_noise"))
    np.testing.assert_array_equal(det.bla.var_total, ref.bla.var_total)
    shaped = shape_multisine(base, distortion_ratio(ref.bla, n_periods=35), AmplitudeShaping())
    np.testing.assert_array_equal(det.shaped.scale, shaped.scale)
    # the identification experiment runs with the shaped excitation, in 4 realizations
    exp = out["experiment"]
    np.testing.assert_array_equal(exp.multisine.amplitudes, shaped.multisine.amplitudes)
    assert exp.bla.n_realizations == 4 and exp.frf.n_periods_used == 4 * 35
    r = bla_results(cfg, out)
    assert r["bla"]["detected"] and set(r["bla"]["ratio_total_over_noise"]["below_100"]) == {"z", "y"}
    assert r["bla"]["shaping"]["n_lines_shaped"] == shaped.n_shaped
    assert r["bla"]["max_error_over_total_std_130_190"] > 0
    html = build_html("bla", [bla_section(r)])
    assert "noise + distortion" in html and html.count("<img") == 3


def test_no_detection_is_the_thesis_single_realization():
    cfg = load_config(overrides={"experiment": {"duration_s": 40.0, "n_transient_periods": 5,
                                                "n_realizations": 1, "detection_duration_s": 0.0}})
    out = {}
    for st in stages_until("experiment"):
        out[st.name] = st.compute(StageInputs(cfg, {n: out[n] for n in st.needs}, lambda *a: None))
    assert out["bla"].bla is None and out["experiment"].bla is None
    assert out["experiment"].frf.n_periods_used == 35
    r = bla_results(cfg, out)
    assert r == {"bla": {"detected": False}}
    assert "not shaped" in build_html("bla", [bla_section(r)])
