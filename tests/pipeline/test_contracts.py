"""Typed contracts between the stages (issue 19, item 3).

Reference: the source of ``src/inferctl/pipeline``.  A stage reads its inputs through the typed
keys of :mod:`inferctl.pipeline.keys` (``inp.get(keys.KEXP)``), never by string subscripts of
``inp.up``; the truth is a capability of the plant, never detected by type or looked up with a
fallback; the twin's graph is the only graph.
"""

import ast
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


#: Modules of ``pipeline/`` that write no ``results.json`` keys (with the reason).
_NOT_WRITERS = {"config_schema.py": "dotted names of [twin.params] keys, for its own error messages"}


def _f_string_keys(tree: ast.AST) -> list[int]:
    """Lines of f-strings used as a dict key: literal, comprehension or subscript assignment."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            keys_ = [k for k in node.keys if k is not None]
        elif isinstance(node, ast.DictComp):
            keys_ = [node.key]
        elif isinstance(node, ast.Subscript) and isinstance(node.ctx, ast.Store):
            keys_ = [node.slice]
        else:
            continue
        lines += [k.lineno for k in keys_ if isinstance(k, ast.JoinedStr)]
    return lines


def test_the_f_string_key_counter_counts():
    src = 'a = {f"{n}_x": 1}\nb = {f"it{k}": v for k, v in s}\nc[f"{n}_y"] = 2\nd = {"x": f"{n}"}\n'
    assert _f_string_keys(ast.parse(src)) == [1, 2, 3]


def test_no_f_string_dict_keys_in_the_pipeline_writers():
    bad = {}
    for f in sorted(PIPELINE.glob("*.py")):
        if f.name not in _NOT_WRITERS:
            lines = _f_string_keys(ast.parse(f.read_text(encoding="utf-8")))
            if lines:
                bad[f.name] = lines
    assert bad == {}


def test_fine_response_and_snapshots_round_trip():
    import numpy as np  # noqa: PLC0415

    from inferctl.report.figures import FineResponse, Snapshots  # noqa: PLC0415

    f, a, b = np.arange(3.0), np.ones(3), np.zeros(3)
    fr = FineResponse.from_json(FineResponse(f, a, b).to_json())
    assert (fr.freqs_hz, fr.Gz, fr.Gy) == (f, a, b)
    # snapshots of iterations 15 and 50 of a run that stopped after 9 are dropped
    snaps = Snapshots.of({50: b, 4: a, 15: b, 5: b, 9: a}, max_iteration=9)
    assert snaps.to_json() == {"iterations": [4, 5, 9], "values": [a, b, a]}
    assert Snapshots.from_json(snaps.to_json()).items() == [(4, a), (5, b), (9, a)]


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


def test_report_by_truth_picks_the_variant_the_stage_wrote():
    from inferctl.pipeline.stage import report_by_truth  # noqa: PLC0415

    render = report_by_truth(lambda r: "with truth", lambda r: "without", lambda r: "twin" in r)
    assert (render({"twin": {}}), render({"plant_source": {}})) == ("with truth", "without")
