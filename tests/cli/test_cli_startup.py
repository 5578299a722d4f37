"""Start-up of the ``inferctl`` command: ``--help`` without the numerical stack, an early first line.

References: ``sys.modules`` of a fresh interpreter (which modules an import chain loaded; not a
timing), and the stage graph itself for the parser's snapshot
(:mod:`inferctl.cli._help_data`).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import inferctl
import inferctl.cli._help_data as help_data
import inferctl.cli.main as cli
from inferctl.pipeline.config_schema import PLANT_KINDS
from inferctl.pipeline.graph import stage_names, stage_table_text
from inferctl.pipeline.mimo_graph import MIMO_STAGES
from inferctl.pipeline.store import DEFAULT_CACHE_MAX_MB

SRC = Path(__file__).resolve().parents[2] / "src"
HEAVY = ("numpy", "scipy", "control", "matplotlib", "numba", "dask", "distributed", "rich", "pyarrow")

_LOADED = """
import json, sys
import inferctl.cli.main as cli
try:
    cli.main({argv!r})
except SystemExit:
    pass
print(json.dumps(sorted({{m.split(".")[0] for m in sys.modules}} & set({heavy!r}))))
"""


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    return env


def _heavy_loaded(argv: list[str]) -> list[str]:
    code = _LOADED.format(argv=argv, heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True,
                         check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["run", "--help"], ["sweep", "--help"],
                                  ["plan", "--help"], ["cache", "--help"], ["config", "--help"],
                                  ["twin", "--help"], ["run", "--until", "nope"]])
def test_help_loads_no_numerical_stack(argv):
    """``inferctl --help`` (and every ``SUB --help``, a usage error) imports none of HEAVY."""
    assert _heavy_loaded(argv) == []


def test_the_package_facade_is_lazy():
    """``import inferctl`` loads nothing heavy; a public name loads its module on first use."""
    code = ("import json, sys\nimport inferctl\nbefore = 'numpy' in sys.modules\n"
            "f = inferctl.hinf_norm\nprint(json.dumps([before, 'numpy' in sys.modules, "
            "f.__module__, 'hinf_norm' in dir(inferctl)]))")
    out = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True,
                         check=True, timeout=120)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == [False, True, "inferctl.lti.norms", True]
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = inferctl.nope


def test_help_snapshot_matches_the_graph():
    """The parser's snapshot equals what the graph, the schema and the store define."""
    hint = ("inferctl.cli._help_data is stale: regenerate its constants from "
            "inferctl.pipeline.graph (stage_names(), stage_table_text())")
    assert stage_names() == help_data.STAGE_NAMES, hint
    assert stage_table_text() == help_data.STAGE_TABLE_TEXT, hint
    assert stage_names(MIMO_STAGES) == help_data.MIMO_STAGE_NAMES, hint
    assert PLANT_KINDS == help_data.PLANT_KINDS
    assert DEFAULT_CACHE_MAX_MB == help_data.DEFAULT_CACHE_MAX_MB


def test_help_texts(capsys):
    """Issue 18's stale texts: the run covers Ch. 2-7; the cache size is the measured one."""
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    text = capsys.readouterr().out
    assert "Ch. 2-7" in text
    assert "Ch. 2-5" not in text
    assert "--blas-threads N" in text and "OMP_NUM_THREADS" in text
    with pytest.raises(SystemExit):
        cli.main(["cache", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "40 MB" not in text
    assert "10.7 MB" in text


def test_bad_thread_count_is_a_usage_error(capsys):
    """``--blas-threads 0``: one line, exit 2, before anything is computed."""
    with pytest.raises(SystemExit) as exc:
        cli.main(["run", "--blas-threads", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "BLAS thread count" in err and len(err.strip().splitlines()) == 1


def test_blas_threads_before_or_after_the_command():
    """``inferctl --blas-threads 2 run`` and ``inferctl run --blas-threads 2`` parse alike."""
    parser = cli._build_parser()
    assert parser.parse_args(["--blas-threads", "2", "run"]).blas_threads == 2
    assert parser.parse_args(["run", "--blas-threads", "3"]).blas_threads == 3
    assert parser.parse_args(["run"]).blas_threads is None


def test_first_progress_line_comes_before_the_stack(tmp_path):
    """``inferctl run``'s first stderr line is written before numpy is imported (so within the
    first fraction of a second, whatever the import costs), and it names the thread policy."""
    code = f"""
import json, sys
seen = []
class Spy:
    def write(self, s):
        if s.strip():
            seen.append([s.strip(), "numpy" in sys.modules])
        return len(s)
    def flush(self):
        pass
    def isatty(self):
        return False
sys.stderr = Spy()
import inferctl.cli.main as cli
rc = cli.main(["run", "--out", {str(tmp_path / "out")!r}, "--until", "plant"])
sys.stdout.write(json.dumps([rc, seen[:3]]) + "\\n")
"""
    env = {k: v for k, v in _env().items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                                        "MKL_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True, timeout=300, cwd=tmp_path)
    rc, seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert rc == 0
    (first, numpy_loaded), (second, _) = seen[0], seen[1]
    assert "startup: loading" in first and "BLAS threads: 1 (default)" in first
    assert not numpy_loaded
    assert "startup: done in" in second
