"""Configuration merge/validation, atomic writes and the stage cache."""

import json

import numpy as np
import pytest

from inferctl._io import atomic_write_json
from inferctl.errors import DataError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.stages import twin_params
from inferctl.pipeline.store import StageCache


def test_defaults_are_the_thesis_setup():
    c = load_config()
    # Sec. 4.5.2 and eq. (4.19): K_exp corner frequencies, W1 corners, beta1 = beta2 = 1.25
    assert (c.data["kexp"]["fz_hz"], c.data["kexp"]["fp_hz"]) == (3.67, 77.0)
    assert (c.data["kexp"]["fi_hz"], c.data["kexp"]["fr_hz"]) == (2.75, 121.0)
    assert c.data["kexp"]["crossover_hz"] == 11.0
    assert c.data["weights"]["w1_fz_hz"] == 20.0 and c.data["weights"]["w1_fr_hz"] == 480.0
    assert c.data["weights"]["beta1"] == 1.25 == c.data["weights"]["beta2"]
    assert c.data["experiment"]["duration_s"] == 1200.0  # Sec. 2.2.3
    assert c.data["identification"]["n_lawson"] == 50  # Sec. 4.5.3


def test_user_file_merge_and_unknown_keys(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[weights]\nbeta1 = 2.0\n")
    assert load_config(p).data["weights"]["beta1"] == 2.0
    p.write_text("[weights]\nbeta3 = 2.0\n")
    with pytest.raises(DataError, match=r"weights\.beta3 = 2\.0: unknown configuration key"):
        load_config(p)
    with pytest.raises(DataError, match="integer number of periods"):
        load_config(overrides={"experiment": {"duration_s": 10.5}})
    with pytest.raises(DataError, match="must be a finite number"):
        load_config(overrides={"weights": {"alpha": "one"}})


def test_atomic_json_roundtrip_and_nonfinite(tmp_path):
    path = tmp_path / "r.json"
    atomic_write_json(path, {"a": np.arange(3.0), "b": float("inf"), "c": np.float64(2.5)})
    data = json.loads(path.read_text())
    assert data == {"a": [0.0, 1.0, 2.0], "b": None, "c": 2.5}
    assert not list(tmp_path.glob(".*tmp"))


def test_cache_recomputes_only_on_changed_inputs(tmp_path):
    calls = []
    cache = StageCache(tmp_path)

    def compute():
        calls.append(1)
        return np.arange(4)

    r1, k1 = cache.run("frf", "1", {"x": 1}, compute)
    r2, k2 = cache.run("frf", "1", {"x": 1}, compute)
    _, k3 = cache.run("frf", "1", {"x": 2}, compute)
    assert len(calls) == 2 and k1 == k2 != k3
    np.testing.assert_array_equal(r2, r1)
    assert cache.hits == ["frf"] and cache.misses == ["frf", "frf"]


def test_order_auto_or_integer():
    assert load_config().data["identification"]["order"] == "auto"
    assert load_config(overrides={"identification": {"order": 9}}).data["identification"]["order"] == 9
    with pytest.raises(DataError, match="integer >= 1"):
        load_config(overrides={"identification": {"order": 0}})
    with pytest.raises(DataError, match="order_range"):
        load_config(overrides={"identification": {"order_range": []}})


def test_twin_params_override_and_errors():
    # TwinParams default zeta_flexible is 0.008 (documented in inferctl.plant.twin)
    assert twin_params(load_config()).zeta_flexible == 0.008
    p = twin_params(load_config(overrides={"twin": {"params": {"zeta_flexible": 0.01,
                                                                "delay_samples": 2}}}))
    assert p.zeta_flexible == 0.01
    assert p.delay_samples == 2
    assert isinstance(p.delay_samples, int)
    with pytest.raises(DataError, match="not a scalar parameter"):
        twin_params(load_config(overrides={"twin": {"params": {"zeta": 0.01}}}))
    with pytest.raises(DataError, match="must be a finite number"):
        twin_params(load_config(overrides={"twin": {"params": {"zeta_flexible": "high"}}}))
