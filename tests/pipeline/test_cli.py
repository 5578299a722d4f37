"""The command line: help on every subcommand, config round trip, clear errors."""

import tomllib

import pytest

from inferctl.cli.main import main


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["config", "--help"],
                                  ["twin", "--help"]])
def test_help_on_every_subcommand(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: inferctl" in out


def test_config_prints_defaults_as_toml(capsys):
    assert main(["config"]) == 0
    cfg = tomllib.loads(capsys.readouterr().out)
    assert cfg["kexp"]["crossover_hz"] == 11.0  # Sec. 4.5.2
    assert cfg["identification"]["n_lawson"] == 50  # Sec. 4.5.3


def test_bad_config_is_a_clear_error(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[experiment]\nduration_s = 10.5\n")
    assert main(["run", "--config", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "integer number of periods" in err


def test_twin_command_lists_modes(capsys):
    assert main(["twin"]) == 0
    out = capsys.readouterr().out
    assert "34.70" in out  # mode 3 of the twin (thesis: 35 Hz)
