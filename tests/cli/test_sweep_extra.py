"""``inferctl sweep`` without the optional extra ``inferctl[sweep]``: one line naming it, exit 2.

Reference: the issue's statement (item 5) and the exit codes of ``inferctl.cli.main.EXIT_CODES``
(2: a command whose optional extra is not installed).  The missing package is simulated by
``sys.modules[name] = None``, which makes ``import name`` raise ``ModuleNotFoundError`` exactly
as in an install without it.
"""

from __future__ import annotations

import sys

import pytest

from inferctl.cli import main as cli

EXPECTED = """inferctl sweep needs the optional extra "sweep": pip install 'inferctl[sweep]'"""


@pytest.fixture
def sweep_file(tmp_path):
    p = tmp_path / "sweep.toml"
    p.write_text('[[sweep.variant]]\nname = "a"\nseed = 1\n', encoding="utf-8")
    return p


@pytest.mark.parametrize("missing", ["dask", "distributed", "pyarrow"])
def test_sweep_without_the_extra_prints_one_line(missing, sweep_file, tmp_path, monkeypatch, capsys):
    for mod in [m for m in sys.modules if m == "inferctl.pipeline.sweep" or m.startswith(
            ("inferctl.pipeline.sweep_report", missing + ".", "dask.", "distributed."))]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, missing, None)
    if missing == "dask":
        monkeypatch.setitem(sys.modules, "dask.distributed", None)
    rc = cli.main(["sweep", str(sweep_file), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert rc in cli.EXIT_CODES
    assert err.splitlines() == [EXPECTED]
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_message_is_the_cli_constant():
    assert cli.SWEEP_EXTRA_MISSING == EXPECTED
    assert set(cli.SWEEP_EXTRA_MODULES) == {"dask", "distributed", "pyarrow"}
