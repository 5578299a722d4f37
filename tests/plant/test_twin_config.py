"""Every twin parameter from ``[twin.params]``: coverage, checks, nested tables, per-mode damping."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.stages import twin_params
from inferctl.plant.beam import BeamGeometry, Material
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.plant.twin_config import TWIN_PARAM_SPECS, twin_param_docs, twin_params_from_mapping


def test_every_field_has_a_spec() -> None:
    """Reference: the dataclass fields of TwinParams (nested ones by their own fields)."""
    want = set()
    for f in fields(TwinParams):
        if f.name == "geometry":
            want |= {f"geometry.{g.name}" for g in fields(BeamGeometry)}
        elif f.name == "material":
            want |= {f"material.{g.name}" for g in fields(Material)}
        else:
            want.add(f.name)
    assert set(TWIN_PARAM_SPECS) == want
    docs = twin_param_docs()
    assert set(docs) == want
    assert "default 0.008" in docs["zeta_flexible"]


def test_nested_values_reach_the_twin() -> None:
    """Stiffness E x1.2 scales every beam mode above the suspension by sqrt(1.2) only approximately
    (point masses and springs stay); the closed-form reference is the free-free beam's sqrt(E)
    scaling, which the 35 Hz mode (mostly beam bending) follows to within 3 %."""
    base = TwinParams()
    cfg = load_config(overrides={"twin": {"params": {
        "material": {"youngs_modulus_pa": 1.2 * base.material.youngs_modulus_pa},
        "sensor_gains": [1.0, 1.0, 1.0], "delay_samples": 2}}})
    p = twin_params(cfg)
    assert p.material.youngs_modulus_pa == pytest.approx(1.2 * 194.8e9)
    assert p.material.density_kg_m3 == 7850.0
    assert p.sensor_gains == (1.0, 1.0, 1.0)
    assert p.delay_samples == 2
    f0 = DigitalTwin.build(base.linear()).beam_modes_hz()[2]
    f1 = DigitalTwin.build(p.linear()).beam_modes_hz()[2]
    assert f1 / f0 == pytest.approx(math.sqrt(1.2), rel=0.03)


def test_damping_per_mode() -> None:
    """Reference: the modal damping c_r = 2 zeta_r omega_r of the twin (TwinParams docstring)."""
    p = twin_params_from_mapping({"zeta_flexible_modes": [0.002, 0.004]})
    tw = DigitalTwin.build(p)
    flex = [r for r in range(2, tw.modal.n_modes) if tw.kinds[r] != "bracket"]
    zeta = tw.damping_1_s / (2 * tw.modal.omega_rad_s)
    np.testing.assert_allclose(zeta[flex[:3]], [0.002, 0.004, 0.008], rtol=1e-12)


@pytest.mark.parametrize(("values", "match"), [
    ({"youngs_modulus_pa": 1e11}, "twin.params.youngs_modulus_pa is not a parameter"),
    ({"material": {"density_kg_m3": -1.0}}, r"twin.params.material.density_kg_m3 = -1.0 is outside"),
    ({"sensor_gains": [1.0, 1.0]}, "twin.params.sensor_gains must have 3 elements"),
    ({"actuator_gains": [1.0, "a", 1.0]}, r"twin.params.actuator_gains\[1\] must be a number"),
    ({"delay_samples": 1.5}, "twin.params.delay_samples must be an integer"),
    ({"zeta_flexible": True}, "twin.params.zeta_flexible must be a number"),
    ({"noise_std_m": {"a": 1}}, "twin.params.noise_std_m is not a table"),
])
def test_errors_name_the_key(values: dict, match: str) -> None:
    """Reference: the specification table (type, range, length)."""
    with pytest.raises(DataError, match=match):
        twin_params_from_mapping(values)
