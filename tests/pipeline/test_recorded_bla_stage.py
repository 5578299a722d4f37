"""The ``bla`` stage on the twin: its results and report section (issue 10, item 5).

Reference: the library's BLA (tests/experiment/test_bla.py checks its numbers against the
linear twin); here the stage, appended to the graph after ``experiment``, must give the same
variances as calling the library with the stage's seeds, and render its figure.
"""

import numpy as np

from inferctl.experiment.bla import bla_from_experiments, random_phase_realizations, run_bla_experiments
from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import stages_until
from inferctl.pipeline.stage import StageInputs
from inferctl.pipeline.stage_bla import BLA, N_REALIZATIONS, bla_results, bla_section
from inferctl.pipeline.stages import seed_for
from inferctl.report.document import build_html

SHORT = {"experiment": {"duration_s": 20.0, "n_transient_periods": 5}}


def test_bla_stage_matches_the_library_and_renders():
    cfg = load_config(overrides=SHORT)
    out = {}
    for st in (*stages_until("experiment"), BLA):
        out[st.name] = st.compute(StageInputs(cfg, {n: out[n] for n in st.needs}, lambda *a: None))
    b, truth = out["bla"]
    assert b.n_realizations == N_REALIZATIONS and truth is not None
    seeds = np.random.SeedSequence(seed_for(cfg, "bla_phases")).generate_state(N_REALIZATIONS)
    ref = bla_from_experiments(run_bla_experiments(
        out["plant"].twin, out["kexp"].kexp.K_discrete,
        random_phase_realizations(out["experiment"].multisine, seeds), n_periods=20,
        n_transient=5, seed=seed_for(cfg, "bla_noise")))
    np.testing.assert_array_equal(b.var_total, ref.var_total)
    r = bla_results(cfg, out)
    assert set(r["bla"]["ratio_total_over_noise_below_100"]) == {"z", "y"}
    assert r["bla"]["max_error_over_total_std_130_190"] > 0
    html = build_html("bla", [bla_section(r)])
    assert "noise + distortion" in html and html.count("<img") == 2
