"""Typed contracts between the stages (issue 19, item 3).

Reference: the source of ``src/inferctl/pipeline``.  A stage reads its inputs through the typed
keys of :mod:`inferctl.pipeline.keys` (``inp.get(keys.KEXP)``), never by string subscripts of
``inp.up``; the truth is a capability of the plant, never detected by type or looked up with a
fallback; the twin's graph is the only graph.
"""

from pathlib import Path

import pytest

from inferctl.pipeline import keys
from inferctl.pipeline.graph import STAGES

PIPELINE = Path(__file__).resolve().parents[2] / "src" / "inferctl" / "pipeline"


def _count(needle: str) -> dict[str, int]:
    out = {}
    for f in sorted(PIPELINE.glob("*.py")):
        n = f.read_text(encoding="utf-8").count(needle)
        if n:
            out[f.name] = n
    return out


@pytest.mark.parametrize("needle", ["inp.up[", "cast(DigitalTwin", "isinstance(twin, DigitalTwin)",
                                    "getattr(nom", "getattr(st,", "getattr(kx",
                                    "external_plant_graph"])
def test_no_string_keys_and_no_truth_detection_in_the_pipeline(needle):
    assert _count(needle) == {}


def test_one_key_per_stage():
    names = {k.name for k in (getattr(keys, n) for n in keys.__all__ if n != "ResultKey")}
    assert names == {st.name for st in STAGES}


def test_a_key_names_a_missing_input():
    with pytest.raises(KeyError, match="add it to the stage's needs"):
        keys.KEXP.of({"plant": object()})


def test_no_f_string_figure_keys():
    src = PIPELINE.parent
    bad = {}
    for f in sorted([*PIPELINE.glob("*.py"), *(src / "report").glob("sections_*.py")]):
        text = f.read_text(encoding="utf-8")
        n = sum(text.count(s) for s in ('}_K1"', '}_K2"', '}_rz_z_model"', '}_rz_y_model"',
                                         '}_rz_z_truth_mag"', '}_z_model"', '}_y_model"',
                                         '}_z_twin"', '}_y_twin"', '}_z_{where}"'))
        if n:
            bad[f.name] = n
    assert bad == {}


def test_figure_payloads_round_trip():
    import numpy as np  # noqa: PLC0415

    from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure  # noqa: PLC0415

    f, a, b = np.arange(3.0), np.ones(3), np.zeros(3)
    c = ControllerFigure(f, {"K_exp": a, "K9_NP": (a, b)}).to_json()
    assert sorted(c) == ["K9_NP_K1", "K9_NP_K2", "K_exp", "freqs_hz"]
    assert ControllerFigure.from_json(c).responses["K9_NP"] == (a, b)
    cl = ClosedLoopFigure(f, {"K9_NP": (a, b)}, {"K9_NP": b}).to_json()
    assert sorted(cl) == ["K9_NP_rz_y_model", "K9_NP_rz_z_model", "K9_NP_rz_z_truth_mag", "freqs_hz"]
    back = ClosedLoopFigure.from_json(cl)
    assert back.model["K9_NP"] == (a, b) and back.truth_mag["K9_NP"] is b
    st = StepFigure(f, {"model": {"K4_NP": (a, b)}, "twin": {"K4_NP": (b, a)}}).to_json()
    assert sorted(st) == ["K4_NP_y_model", "K4_NP_y_twin", "K4_NP_z_model", "K4_NP_z_twin", "t_s"]
    assert StepFigure.from_json(st).on("twin") == {"K4_NP": (b, a)}


def test_a_stage_sees_only_the_config_sections_of_its_cache_key():
    from dataclasses import replace  # noqa: PLC0415

    from inferctl.pipeline.config import load_config  # noqa: PLC0415
    from inferctl.pipeline.stage import declared_config, stage_inputs  # noqa: PLC0415

    cfg = load_config()
    kexp = next(st for st in STAGES if st.name == "kexp")
    view = declared_config(kexp, cfg)
    assert stage_inputs(kexp, cfg, {"plant": "k"})["config"] == dict(view.data)
    assert set(view.data) == {"seed", "kexp", "experiment"} and view.seed == cfg.seed
    with pytest.raises(KeyError, match="does not declare it in Stage"):
        view.section("weights")
    assert set(declared_config(replace(kexp, config=()), cfg).data) == set()
