"""The README's benchmark tables are the files the benchmark scripts wrote (no benchmark is run).

``benchmarks/results/NAME.md`` is written by ``benchmarks/bench_NAME.py``; the README holds it
verbatim between ``<!-- bench:NAME:begin -->`` and ``<!-- bench:NAME:end -->``
(``benchmarks/readme_tables.py`` copies it).  A re-run benchmark without the README update, or
a hand edit of a README table, fails here.
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "benchmarks" / "readme_tables.py")
assert _spec is not None and _spec.loader is not None
rt = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rt)

REQUIRED = ("norms", "mu", "hinfsyn")  # the README quotes these benchmarks


def test_readme_blocks_match_results_files():
    text = (ROOT / "README.md").read_text()
    spans = rt.blocks(text)
    missing = [name for name in REQUIRED if name not in spans]
    assert not missing, f"README lacks the blocks bench:{missing} (run benchmarks/readme_tables.py)"
    msgs = rt.drift(text)
    assert not msgs, "; ".join(msgs) + " (run: python benchmarks/readme_tables.py)"


def _results(tmp_path, **files):
    for name, body in files.items():
        (tmp_path / f"{name}.md").write_text(body)
    return tmp_path


def test_render_replaces_only_block_contents(tmp_path):
    d = _results(tmp_path, a="| x |\n|---|\n| 1 |\n", b="B\n")
    text = ("intro\n<!-- bench:a:begin -->\nold\nlines\n<!-- bench:a:end -->\nmiddle\n"
            "<!-- bench:b:begin -->\n<!-- bench:b:end -->\ntail")
    out = rt.render(text, d)
    assert out == ("intro\n<!-- bench:a:begin -->\n| x |\n|---|\n| 1 |\n<!-- bench:a:end -->\n"
                   "middle\n<!-- bench:b:begin -->\nB\n<!-- bench:b:end -->\ntail")
    assert rt.drift(out, d) == []
    assert rt.render(out, d) == out  # idempotent


def test_drift_reports_edits_and_unshown_files(tmp_path):
    d = _results(tmp_path, a="A\n", c="C\n")
    text = rt.render("<!-- bench:a:begin -->\n<!-- bench:a:end -->\n", d)
    assert len(rt.drift(text, d)) == 1 and "c.md" in rt.drift(text, d)[0]
    edited = text.replace("A\n", "A!\n")
    assert any("bench:a differs" in m for m in rt.drift(edited, d))
    orphan = "<!-- bench:z:begin -->\nZ\n<!-- bench:z:end -->\n"
    assert any("bench:z has no results file" in m for m in rt.drift(orphan, d))


@pytest.mark.parametrize("text", [
    "<!-- bench:a:begin -->\nx\n",
    "x\n<!-- bench:a:end -->\n",
    "<!-- bench:a:begin -->\n<!-- bench:b:begin -->\n<!-- bench:b:end -->\n<!-- bench:a:end -->\n",
    "<!-- bench:a:begin -->\n<!-- bench:a:end -->\n<!-- bench:a:begin -->\n<!-- bench:a:end -->\n",
])
def test_malformed_markers_raise(text):
    with pytest.raises(rt.BlockError):
        rt.blocks(text)
