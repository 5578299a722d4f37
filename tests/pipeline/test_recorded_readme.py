"""The README's "Your own setup" section, run as written (issue 10).

The shell lines of the section's code block are run through ``inferctl.cli.main.main``; the
only edit is the one the README asks for: ``setup.toml`` shortened (40 s identification
experiment, a fixed order, a short D-K iteration) to keep the test fast.  Reference for the
result: the records are the twin's, so the recorded run's identification equals a twin run's
(checked in ``test_recorded_run.py``); here: every command succeeds and the outputs the README names exist.
"""

import json
import re
import shlex
from pathlib import Path

import pytest

from inferctl.cli.main import main

README = Path(__file__).resolve().parents[2] / "README.md"


def _commands():
    text = README.read_text()
    sec = text.split("## Your own setup", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```sh\n(.*?)```", sec, re.S).group(1)
    return [ln.strip() for ln in block.splitlines() if ln.strip().startswith("inferctl ")]


def test_readme_section_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    cmds = _commands()
    assert cmds[0] == "inferctl config > setup.toml" and cmds[-1].startswith("inferctl run")
    for cmd in cmds:
        argv, _, target = cmd.partition(">")
        code = main(shlex.split(argv)[1:])
        out = capsys.readouterr().out
        assert code == 0, cmd
        if target:
            Path(target.strip()).write_text(out)
            # the user's edit: a short experiment for the test
            toml = Path(target.strip()).read_text()
            toml = toml.replace("duration_s = 1200.0", "duration_s = 40.0")
            toml = toml.replace("n_realizations = 8", "n_realizations = 2")
            toml = re.sub(r'order = "auto"', "order = 13", toml)
            toml = re.sub(r"n_lawson = \d+", "n_lawson = 10", toml)
            toml = re.sub(r"n_transient_periods = \d+", "n_transient_periods = 5", toml)
            toml = re.sub(r"t_end_s = [\d.]+", "t_end_s = 0.4", toml)
            toml = re.sub(r"n_periods = 1200\b", "n_periods = 40", toml)
            # a short D-K iteration (the knobs of tests/pipeline/test_robust_stage.py)
            toml = re.sub(r"dk_max_iter = \d+", "dk_max_iter = 2", toml)
            toml = re.sub(r"dscale_max_order = \d+", "dscale_max_order = 2", toml)
            toml = re.sub(r"\nn_freq = \d+", "\nn_freq = 40", toml)
            toml = re.sub(r"\nreduce = true", "\nreduce = false", toml)
            Path(target.strip()).write_text(toml)
    man = json.loads((tmp_path / "myplan" / "manifest.json").read_text())
    assert man["kexp"]["source"] == "pilot FRF"
    assert man["units"]["u"] == "A" and man["units"]["y"] == "m"
    assert man["experiments"]["identification_1"]["n_periods"] == 20
    assert man["experiments"]["detection_2"]["n_periods"] == 20
    assert man["pending"]["experiments"] == []
    r = json.loads((tmp_path / "myresults" / "results.json").read_text())
    assert r["identification"]["order"] == 13
    assert set(r["plant_source"]["records"]) == set(man["experiments"])
    assert r["config"]["robust"]["n_freq"] == 40 and r["robust"]["J"]["K9_RP"]["J_wc"]["P9"] > 0
    for ext in ("json", "h", "mat"):
        assert (tmp_path / "myresults" / "controllers" / f"K9_NP_identified.{ext}").is_file()
    assert (tmp_path / "myresults" / "report.html").is_file()


def test_recorded_without_data_is_a_clear_error(capsys):
    assert main(["run", "--plant", "recorded", "--quiet"]) == 3  # a configuration error
    assert 'plant.data_dir = "": must name the plan folder' in capsys.readouterr().err


@pytest.mark.parametrize("missing", ["manifest"])
def test_run_on_a_folder_without_plan(tmp_path, capsys, missing):
    assert main(["run", "--plant", "recorded", "--data", str(tmp_path), "--quiet",
                 "--out", str(tmp_path / "o")]) == 1
    assert "manifest.json does not exist" in capsys.readouterr().err
