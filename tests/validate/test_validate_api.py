"""End-to-end validation on the twin (thesis Ch. 6) through :func:`validate_model`.

Setup: the engineer's FEM model (ZOH at 1 kHz) as the "identified" model, ``K_exp`` tuned on
it, the loop-shaping weights of Sec. 4.5.2 (shaped coordinates, as the pipeline uses), and the
four validation experiments of Sec. 6.2.2 on the twin with its nonlinearity off (short runs).
References: the probability level (the truth must lie in the consistent set at about that
rate: the disturbance model's statement, Def. 6.2), the exactness of the GSSV against the disc
geometry (Prop. 6.1), and the issue's JSON layout (item 8).
"""

from __future__ import annotations

import json
from dataclasses import replace

import control
import numpy as np
import pytest

from inferctl.design.kexp import KEXP_PARAMS, design_kexp
from inferctl.design.problems import shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.experiment.datasets import MultisineSpec, run_validation_experiments
from inferctl.plant.fem import engineer_model
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.validate import (
    ValidationOptions,
    datasets_from_experiments,
    dual_youla_identified,
    validate_model,
    validation_to_json,
)


@pytest.fixture(scope="module")
def setup():
    twin = DigitalTwin.build(replace(TwinParams(), bracket_k3_n_m3=0.0))
    fem = engineer_model()
    k = design_kexp(fem[1, 0], params=KEXP_PARAMS, crossover_hz=11.0, ts_s=twin.ts_s)
    weights = Weights().for_plant(fem[1, 0])
    model = control.c2d(fem, twin.ts_s, "zoh")
    dy = dual_youla_identified(model, shaped_controller(k.K_discrete, weights), weights)
    spec = MultisineSpec(ts_s=twin.ts_s, f_min_hz=1.0, f_max_hz=499.0, rms=1.25)
    exps = run_validation_experiments(twin, k.K_discrete, spec, seed=3, n_periods=40,
                                      n_transient=10)
    return twin, dy, datasets_from_experiments(exps)


@pytest.fixture(scope="module")
def result(setup):
    twin, dy, ds = setup
    opt = ValidationOptions(max_order_u=6, max_order_z=8)
    return validate_model(dy, ds, options=opt, truth=twin.frf)


def test_truth_inside_consistent_set(result):
    cov = result.truth.coverage
    p = result.probability
    # Delta_z: one component (probability p); Delta_u: two rotated components (p^2)
    assert cov["gamma_z_consistent"] >= p - 0.02
    assert cov["gamma_u_consistent"] >= p**2 - 0.02
    # the thesis's smallest gamma lies below the truth almost everywhere
    assert cov["gamma_u"] < 0.2 and cov["gamma_z"] < 0.2
    assert cov["overbound_u"] >= cov["gamma_u_consistent"] - 0.02


def test_gssv_agrees_with_exact(result):
    assert result.gssv_max_abs_diff["u"] < 1e-8 and result.gssv_max_abs_diff["z"] < 1e-8
    assert result.bezout_max < 1e-8


def test_overbounds_cover_every_point(result):
    # the set is the intersection of the data sets' consistent sets: W covers its gamma per line
    env = result.envelope
    for ob, g in ((result.overbound_u, env.gamma_u_consistent),
                  (result.overbound_z, env.gamma_z_consistent)):
        assert ob.min_ratio >= 1.0
        assert np.all(ob.magnitude(2 * np.pi * env.freqs_hz) >= g)


def test_envelope_combines_datasets(result):
    env = result.envelope
    counts = np.zeros(env.freqs_hz.size, dtype=int)
    for d in result.datasets.values():
        idx = np.searchsorted(env.freqs_hz, d.freqs_hz)
        counts[idx] += 1
    # the Bonferroni radius ratio sqrt(ln(n / (1 - p)) / ln(1 / (1 - p))) of n data sets
    p = result.probability
    s = np.sqrt(np.log(counts / (1 - p)) / np.log(1 / (1 - p)))
    for d in result.datasets.values():
        idx = np.searchsorted(env.freqs_hz, d.freqs_hz)
        # smallest gamma: the maximum over the data sets (Sec. 6.3)
        assert np.all(env.gamma_z[idx] >= d.gamma_z)
        # consistent Delta_z (one disc per data set, |c| + s rho <= s (|c| + rho)): the
        # intersection is at most the rescaled consistent gamma of every data set
        assert np.all(env.gamma_z_consistent[idx] <= s[idx] * d.gamma_z_consistent * (1 + 1e-9))
    # the 1 Hz grid (1..499 Hz) and the offset grid (1.5..498.5 Hz: f_min = 1 Hz applies)
    assert env.freqs_hz.size == 499 + 498


def test_envelope_option_is_the_maximum(setup):
    _twin, dy, ds = setup
    res = validate_model(dy, ds, options=ValidationOptions(max_order_u=3, max_order_z=3,
                                                           combine="envelope", check_gssv=False))
    env = res.envelope
    for d in res.datasets.values():
        idx = np.searchsorted(env.freqs_hz, d.freqs_hz)
        assert np.all(env.gamma_u_consistent[idx] >= d.gamma_u_consistent)
        assert np.all(res.overbound_u.magnitude(2 * np.pi * d.freqs_hz) >= d.gamma_u_consistent)
    with pytest.raises(DataError, match="combine"):
        validate_model(dy, ds, options=ValidationOptions(combine="union"))


def test_json_section(result):
    js = validation_to_json(result)
    text = json.dumps(js, allow_nan=False)  # strict JSON
    assert set(js) >= {"probability", "bound", "datasets", "per_dataset", "overbound_u",
                       "overbound_z", "coverage_truth"}
    assert js["datasets"] == ["identification", "new_noise", "new_phases", "offset_grid"]
    assert set(js["per_dataset"]["offset_grid"]) >= {"freqs_hz", "gamma_u", "gamma_z",
                                                     "gamma_u_consistent", "gamma_z_consistent"}
    assert set(js["overbound_u"]) >= {"order", "tightness_median", "tightness_p90", "min_ratio",
                                      "model"}
    assert set(js["overbound_u"]["model"]) >= {"zeros_hz", "poles_hz", "gain"}
    assert set(js["coverage_truth"]) == {"gamma_u", "gamma_z", "gamma_u_consistent",
                                         "gamma_z_consistent", "overbound_u", "overbound_z"}
    assert js["per_dataset"]["offset_grid"]["freqs_hz"][0] == 1.5
    assert len(text) > 1000


def test_smallest_bound_option_and_errors(setup):
    _twin, dy, ds = setup
    one = {"new_phases": ds["new_phases"]}
    res = validate_model(dy, one, options=ValidationOptions(bound="smallest", max_order_u=3,
                                                            max_order_z=3, check_gssv=False))
    assert res.bound == "smallest" and res.truth is None
    assert res.overbound_u.min_ratio >= 1.0
    assert np.all(res.overbound_u.magnitude(2 * np.pi * ds["new_phases"].freqs_hz)
                  >= res.datasets["new_phases"].gamma_u)
    with pytest.raises(DataError, match="bound"):
        validate_model(dy, one, options=ValidationOptions(bound="largest"))
    with pytest.raises(DataError, match="at least one"):
        validate_model(dy, {})
