"""The stage graph: one list drives the cache keys, the CLI, the README and the run.

References: the README's stage table must be the one rendered from the list (the list is
the single source); cache keys must change exactly when a declared input changes (SPEC's
cache contract); outputs must be written with mode ``0o666 & ~umask`` (POSIX ``open``).
"""

import os
import re
import stat
from pathlib import Path

import numpy as np
import pytest

from inferctl._io import atomic_write_bytes, atomic_write_json, current_umask
from inferctl.cli.main import main
from inferctl.errors import DataError
from inferctl.pipeline.config import load_config
from inferctl.pipeline.graph import STAGES, check_graph, stage_names, stage_table_markdown, stages_until
from inferctl.pipeline.stage import stage_inputs
from inferctl.pipeline.stages import seed_for
from inferctl.pipeline.store import StageCache

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_stage_table_is_rendered_from_the_graph():
    text = README.read_text(encoding="utf-8")
    m = re.search(r"<!-- stages:begin -->\n(.*?)\n<!-- stages:end -->", text, re.S)
    assert m is not None, "README.md lacks the <!-- stages:begin/end --> markers"
    assert m.group(1) == stage_table_markdown(), "regenerate with inferctl.pipeline.stage_table_markdown()"


def test_graph_is_consistent_and_ordered():
    check_graph()
    names = stage_names()
    assert names[0] == "plant" and names[-1] == "robust"
    for k, st in enumerate(STAGES):
        assert set(st.needs) <= set(names[:k]), st.name
        assert st.thesis and st.what and st.label
    assert [s.name for s in stages_until("experiment")] == ["plant", "kexp", "bla", "experiment"]
    with pytest.raises(DataError, match="unknown stage 'bogus'"):
        stages_until("bogus")


def test_check_graph_rejects_a_dependency_on_a_later_stage():
    by_name = {s.name: s for s in STAGES}
    with pytest.raises(DataError, match="needs \\['experiment'\\]"):
        check_graph((by_name["plant"], by_name["weights"], by_name["experiment"]))
    with pytest.raises(DataError, match="appears twice"):
        check_graph((by_name["plant"], by_name["plant"]))


def test_cache_key_changes_exactly_with_declared_inputs():
    cfg = load_config()
    by_name = {s.name: s for s in STAGES}
    keys = {s.name: f"{s.name}-0" for s in STAGES}
    cache = StageCache(Path("unused"), code_digest="abc")
    ident = by_name["identification"]

    def key(c, k=keys):
        return cache.key(ident.name, ident.version, stage_inputs(ident, c, k))

    k0 = key(cfg)
    assert key(load_config(overrides={"step": {"step_m": 1e-4}})) == k0  # not declared
    assert key(load_config(overrides={"identification": {"n_lawson": 5}})) != k0  # declared
    assert key(cfg, {**keys, "weights": "weights-1"}) != k0  # an upstream stage changed
    assert key(cfg, {**keys, "nominal": "nominal-1"}) == k0  # downstream stage: no effect


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_outputs_are_written_with_the_users_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        assert current_umask() == mask
        p = atomic_write_bytes(tmp_path / "a.bin", b"x")
        q = atomic_write_json(tmp_path / "sub" / "r.json", {"a": 1})
    finally:
        os.umask(old)
    for path in (p, q):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert p.read_bytes() == b"x"
    assert not list(tmp_path.rglob(".*tmp"))


def test_cli_lists_the_stages(capsys):
    assert main(["run", "--stages"]) == 0
    out = capsys.readouterr().out
    for st in STAGES:
        assert re.search(rf"\d\. {st.name}\s+{re.escape(st.thesis)}", out), st.name
    with pytest.raises(SystemExit) as exc:
        main(["run", "--until", "bogus"])
    assert exc.value.code == 2
    assert "invalid choice: 'bogus'" in capsys.readouterr().err


def test_seed_streams_are_independent_and_stable():
    from_name = seed_for(load_config(), "validation")
    assert from_name == seed_for(load_config(), "validation")  # deterministic
    known = {seed_for(load_config(), s) for s in ("pilot_phases", "pilot_noise", "id_phases",
                                                  "id_noise", "step_noise")}
    assert len(known) == 5 and from_name not in known
    # the registered streams are those of the baseline run (SeedSequence([2010, 1..5]))
    assert seed_for(load_config(), "id_noise") == int(np.random.SeedSequence([2010, 4]).generate_state(1)[0])
    with pytest.raises(DataError, match="identifier"):
        seed_for(load_config(), "no such")
