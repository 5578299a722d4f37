"""Typed configuration sections against the one schema table (issue 19, item 3).

References: the schema table ``inferctl.pipeline.config_schema.KEYS`` (names, kinds) and
``config/default.toml`` (defaults).  Every key of the schema is a field of its section's class,
of the key's type, with the file's default as its default, and nothing else is; so a key cannot
exist in one and not in the other.  The reading is checked on a configuration with every value
changed from its default.
"""

import ast
import dataclasses
import typing
from pathlib import Path
from typing import Any

import pytest

from inferctl.pipeline.config import default_config, load_config
from inferctl.pipeline.config_schema import KEYS
from inferctl.pipeline.config_sections import SECTIONS
from inferctl.pipeline.graph import STAGES
from inferctl.pipeline.stage import StageInputs, declared_config

PIPELINE = Path(__file__).resolve().parents[2] / "src" / "inferctl" / "pipeline"

#: Field type of each schema kind.
KIND_TYPE = {"int": int, "float": float, "bool": bool, "choice": str, "path": str,
             "order": int | str, "int_pair": tuple[int, ...], "channels": str | dict[str, Any]}


def _schema_sections() -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    for full, key in KEYS.items():
        if "." in full:
            sec, name = full.split(".", 1)
            out.setdefault(sec, {})[name] = key.kind
    return out


def test_every_schema_section_has_a_class_and_every_class_a_section():
    schema = _schema_sections()
    assert {c.NAME for c in SECTIONS} == set(schema)
    # and the defaults file has no section (table) without a class
    tables = {k for k, v in default_config().items() if isinstance(v, dict)}
    assert tables == set(schema)


@pytest.mark.parametrize("cls", SECTIONS, ids=lambda c: c.NAME)
def test_fields_are_the_schema_keys_with_their_types_and_defaults(cls):
    schema = _schema_sections()[cls.NAME]
    defaults = default_config()[cls.NAME]
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    open_tables = {k for k, v in defaults.items() if isinstance(v, dict)}  # twin.params
    assert set(fields) == set(schema) | open_tables
    assert set(defaults) == set(fields)  # no key of the file without a field, and back
    for name, f in fields.items():
        default = f.default_factory() if f.default is dataclasses.MISSING else f.default
        file_default = defaults[name]
        if name in open_tables:
            assert default == file_default == {}
            continue
        assert hints[name] == KIND_TYPE[schema[name]], name
        expected = tuple(file_default) if isinstance(file_default, list) else file_default
        assert default == expected and type(default) is type(expected), name


def test_sections_read_the_configuration():
    # values changed from the defaults, of each kind (float, choice, order, int pair, bool, int)
    over: dict[str, dict[str, object]] = {"weights": {"beta1": 2.5, "criterion": "thesis"},
                                          "identification": {"order": 9, "order_range": [6, 8]},
                                          "robust": {"reduce": False, "n_freq": 121}}
    cfg = load_config(overrides=over)
    by_name = {c.NAME: c for c in SECTIONS}
    w = by_name["weights"].of(cfg)
    assert (w.beta1, w.criterion, w.beta2) == (2.5, "thesis", 1.25)  # type: ignore[attr-defined]
    idc = by_name["identification"].of(cfg)
    assert (idc.order, idc.order_range) == (9, (6, 8))  # type: ignore[attr-defined]
    r = by_name["robust"].of(cfg)
    assert (r.reduce, r.n_freq, r.certify) == (False, 121, True)  # type: ignore[attr-defined]


def test_a_stage_reads_only_the_sections_it_declares():
    cfg = load_config()
    by_name = {c.NAME: c for c in SECTIONS}
    ident = next(st for st in STAGES if st.name == "identification")
    inp = StageInputs(declared_config(ident, cfg), {}, lambda *_: None)
    assert inp.section(by_name["identification"]).n_lawson == 50  # type: ignore[attr-defined]
    with pytest.raises(KeyError, match=r"does not declare it in Stage\.config"):
        inp.section(by_name["weights"])


def _is_string_read(node: ast.AST) -> bool:
    if isinstance(node, ast.Call):  # x.section("name")
        f, args = node.func, node.args
        return (isinstance(f, ast.Attribute) and f.attr == "section" and bool(args)
                and isinstance(args[0], ast.Constant) and isinstance(args[0].value, str))
    if isinstance(node, ast.Subscript):  # cfg.data[...], inp.cfg.data[...]
        v = node.value
        return isinstance(v, ast.Attribute) and v.attr == "data" and "cfg" in ast.unparse(v.value)
    return False


def _config_string_reads(tree: ast.AST) -> list[int]:
    """Lines reading the configuration by string: ``x.section("name")`` and ``<cfg>.data[...]``."""
    return sorted(node.lineno for node in ast.walk(tree) if _is_string_read(node))


def test_the_config_read_counter_counts():
    src = 'a = cfg.section("kexp")["fz_hz"]\nb = inp.cfg.data["step"]\nc = s.section(StepSection)\n'
    assert _config_string_reads(ast.parse(src)) == [1, 2]


def test_no_string_reads_of_the_configuration_in_the_stages():
    reads = {}
    for f in sorted(PIPELINE.glob("*.py")):
        if f.name == "config_sections.py":  # the one reader: ConfigSection.of
            continue
        lines = _config_string_reads(ast.parse(f.read_text(encoding="utf-8")))
        if lines:
            reads[f.name] = len(lines)
    assert {k: v for k, v in reads.items() if k.startswith("stage_")} == {}
    assert reads == {}  # nor elsewhere in pipeline/
