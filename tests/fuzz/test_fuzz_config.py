"""Fuzz the configuration and the command line: any TOML value of any type at any key.

Property (issue 11): loading a configuration, checking a file (``inferctl config --check``) or
parsing ``inferctl run`` arguments ends in a clean result or an inferctl error with a message,
never another exception; and a configuration that loads gives the cheap downstream builders
(twin parameters, seeds, K_exp corners, the multisine grid) no exception either.  ``run`` is
stubbed after validation, so no example computes anything.
"""

import math
import tomllib

import tomli_w
from fuzzing import FUZZ, expect_clean
from hypothesis import given
from hypothesis import strategies as st

import inferctl.cli.main as cli
from inferctl.errors import InferctlError
from inferctl.pipeline.config import RunConfig, default_config, load_config
from inferctl.pipeline.config_schema import KEYS, twin_default
from inferctl.pipeline.kexp_steps import kexp_params
from inferctl.pipeline.run import RunResult
from inferctl.pipeline.stages import seed_for, twin_params
from inferctl.plant.twin_config import TWIN_PARAM_SPECS

_DEFAULTS = default_config()
_TWIN = [f"twin.params.{k}" for k in TWIN_PARAM_SPECS]
_PATHS = sorted({*KEYS, *_TWIN,
                 *(s for s, v in _DEFAULTS.items() if isinstance(v, dict)),
                 "twin.params", "weights.beta3", "nosuch", "experiment.nosuch.deeper"})

_scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["auto", "random", "schroeder", "crest", "true", "1e3", "nan"]),
    st.dates(), st.times(), st.datetimes(),
)
_values = st.recursive(_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=3)),
    max_leaves=6)


def _near_default(path: str):
    """Values close to a key's valid range: the default scaled, shifted, or its type changed."""
    cur = _DEFAULTS
    for part in path.split("."):
        cur = cur.get(part, None) if isinstance(cur, dict) else None
    if isinstance(cur, bool) or cur is None:
        return _values
    if isinstance(cur, (int, float)):
        return st.one_of(st.sampled_from([0, -1, 1, 2, 0.5, 1e9, -0.0]).map(lambda f: type(cur)(f * cur)),
                         st.floats(min_value=-1e4, max_value=1e4), st.integers(-10, 10**4), _values)
    if isinstance(cur, list):
        return st.one_of(st.lists(st.integers(-3, 600), max_size=3), _values)
    return _values


@st.composite
def overrides(draw):
    out: dict = {}
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(_PATHS))
        value = draw(st.one_of(_near_default(path), _values))
        cur = out
        parts = path.split(".")
        for part in parts[:-1]:
            nxt = cur.setdefault(part, {})
            if not isinstance(nxt, dict):
                break
            cur = nxt
        else:
            cur[parts[-1]] = value
    return out


@st.composite
def near_valid(draw):
    """One or two keys set near their defaults: about half of these configurations are valid."""
    out: dict = {}
    for _ in range(draw(st.integers(1, 2))):
        path = draw(st.sampled_from(sorted({*KEYS, *_TWIN})))
        cur = _DEFAULTS
        for part in path.split("."):
            cur = cur.get(part) if isinstance(cur, dict) else None
        if cur is None:
            cur = twin_default(path.removeprefix("twin.params."))
        if isinstance(cur, bool):
            value = draw(st.booleans())
        elif isinstance(cur, (int, float)):
            factor = draw(st.sampled_from([0.5, 0.9, 1.0, 1.1, 2.0, 10.0]))
            value = type(cur)(cur * factor) if cur else draw(st.integers(0, 3))
        elif isinstance(cur, list):
            lo = draw(st.integers(1, 20))
            value = [lo, lo + draw(st.integers(0, 10))]
        else:
            value = draw(st.sampled_from(["auto", 9, 13, "random", "crest", "schroeder"]))
        parts = path.split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def _downstream(cfg: RunConfig) -> None:
    """Cheap consumers of a valid configuration must accept it."""
    p = twin_params(cfg)
    assert math.isfinite(p.ts_s) and p.ts_s > 0
    seed_for(cfg, "id_noise")
    kexp_params(cfg)
    ex = cfg.data["experiment"]
    n = ex["duration_s"] / ex["period_s"]
    assert abs(n - round(n)) < 1e-6 and round(n) - ex["n_transient_periods"] >= 2
    assert ex["f_max_hz"] < 0.5 / p.ts_s
    assert isinstance(cfg.data["seed"], int) and not isinstance(cfg.data["seed"], bool)


@FUZZ
@given(st.one_of(overrides(), near_valid()))
def test_any_value_at_any_key_is_clean(ov):
    res = expect_clean(load_config, overrides=ov)
    if isinstance(res, RunConfig):
        expect_clean(_downstream, res)


def _toml_safe(obj):
    """tomli_w cannot write None or mixed containers of tables; drop what TOML cannot hold."""
    if isinstance(obj, dict):
        return {str(k): _toml_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_toml_safe(v) for v in obj]
    return obj


@FUZZ
@given(overrides(), st.integers(0, 40), st.binary(max_size=8))
def test_config_check_of_any_file_is_clean(tmp_path_factory, ov, cut, junk):
    path = tmp_path_factory.mktemp("cfg") / "c.toml"
    try:
        text = tomli_w.dumps(_toml_safe(ov))
    except (TypeError, ValueError):
        text = "seed = 1\n"
    data = text.encode("utf-8")
    if cut:  # truncate and append junk: broken TOML, broken UTF-8
        data = data[: max(len(data) - cut, 0)] + junk
    path.write_bytes(data)
    res = expect_clean(cli.main, ["config", "--check", str(path)])
    assert res in (0, 3) or isinstance(res, InferctlError), res


def _fake_run(cfg, out, **_kw):
    return RunResult(out / "report.html", out / "results.json", (), (), {}, ())


_ARG_TEXT = st.one_of(st.text(max_size=10), st.sampled_from(
    ["-1", "0", "7.9", "nan", "inf", "-inf", "1e400", "12", "1200", "auto", "9", "500", "0x10", " 7", "1_0"]))


@FUZZ
@given(st.dictionaries(st.sampled_from(["--seed", "--duration", "--order", "--until", "--cache-max-mb"]),
                       _ARG_TEXT, max_size=4),
       st.booleans())
def test_run_arguments_are_clean(tmp_path_factory, monkeypatch, opts, out_is_file):
    monkeypatch.setattr("inferctl.pipeline.run.run_pipeline", _fake_run)  # validate only, never compute
    out = tmp_path_factory.mktemp("out")
    if out_is_file:
        out = out / "file"
        out.write_text("x")
    argv = ["run", "--quiet", "--out", str(out)]
    for k, v in opts.items():
        argv += [f"{k}={v}"]
    try:
        rc = expect_clean(cli.main, argv)
    except SystemExit as exc:  # argparse: usage error
        rc = exc.code
    assert rc in cli.EXIT_CODES or isinstance(rc, InferctlError), rc


def test_toml_round_trip_of_the_defaults_is_valid():
    # the printed defaults are themselves a valid file (reference: default.toml)
    text = tomli_w.dumps(default_config())
    assert load_config(overrides=tomllib.loads(text)).data == load_config().data

