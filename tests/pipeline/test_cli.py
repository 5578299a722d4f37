"""The command line: help on every subcommand, config round trip, one-line errors, exit codes.

Every case of issue 11's list runs through ``main`` and must exit with the documented code
(``inferctl.cli.main.EXIT_CODES``) and one line on stderr, never a traceback; the expected
messages are the schema's (tests/pipeline/test_config_schema.py).
"""

import dataclasses
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

import inferctl.cli.main as cli
import inferctl.pipeline.run as run_module
from inferctl.cli.main import EXIT_CODES, main
from inferctl.pipeline import graph, outputs

SRC = str(Path(__file__).resolve().parents[2] / "src")


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["config", "--help"],
                                  ["twin", "--help"], ["cache", "--help"]])
def test_help_on_every_subcommand_lists_exit_codes(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: inferctl" in out
    assert "exit codes:" in out
    for code in EXIT_CODES:
        assert f"  {code:<4} " in out


def test_config_prints_defaults_as_toml(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    cfg = tomllib.loads(out)
    assert cfg["kexp"]["crossover_hz"] == 11.0  # Sec. 4.5.2
    assert cfg["identification"]["n_lawson"] == 50  # Sec. 4.5.3
    assert "# crossover_hz: first crossover of |Gy K_exp| (Sec. 4.5.2) [Hz]" in out
    assert "# zeta_flexible = 0.008" in out  # [twin.params] listed


def _err(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


CLI_CASES = [
    (["run", "--seed", "-1"], 3, "seed = -1: must be an integer >= 0"),
    (["run", "--seed", "7.9"], 3, "--seed 7.9: seed must be an integer"),
    (["run", "--seed", "nan"], 3, "--seed nan: seed must be an integer"),
    (["run", "--duration", "nan"], 3, "--duration nan: experiment.duration_s must be a finite number > 0"),
    (["run", "--duration", "inf"], 3, "--duration inf: experiment.duration_s must be a finite number > 0"),
    (["run", "--duration", "0"], 3, "--duration 0: experiment.duration_s must be a finite number > 0"),
    (["run", "--duration", "ten"], 3, "--duration ten: experiment.duration_s must be a number"),
    (["run", "--order", "500"], 3, "identification.order = 500: must be at most 249"),
    (["run", "--order", "nine"], 3, "--order nine: identification.order must be an integer"),
    (["run", "--until", "nope"], 2, "argument --until: invalid choice"),
    (["nope"], 2, "invalid choice: 'nope'"),
]


@pytest.mark.parametrize(("argv", "code", "message"), CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_cli_mistakes_are_one_line_with_exit_code(argv, code, message, tmp_path, capsys):
    try:
        rc = main([*argv, "--out", str(tmp_path / "o"), "--quiet"] if argv[0] == "run" else argv)
    except SystemExit as exc:
        rc = exc.code
    err = _err(capsys)
    assert rc == code
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()  # rejected before any output or computing


FILE_CASES = [
    ("seed = 7.9\n", "seed = 7.9: must be an integer"),
    ("seed = nan\n", "seed = nan: must be an integer"),
    ("[experiment]\nperiod_s = 0\n", "experiment.period_s = 0: must be a finite number > 0"),
    ("[experiment]\nf_max_hz = 600\n",
     "experiment.f_max_hz = 600.0: must be below the Nyquist frequency 500 Hz"),
    ('[twin]\nnoise = "no"\n', 'twin.noise = "no": must be true or false'),
    ("[identification]\nn_lawson = 2.5\n", "identification.n_lawson = 2.5: must be an integer"),
    ("[kexp]\ncrossover_hz = 600\n",
     "kexp.crossover_hz = 600.0: must be below the Nyquist frequency 500 Hz and inside the excited grid"),
    ("[identification]\norder_range = [14, 5]\n", "identification.order_range = [14, 5]"),
    ("[experiment]\nduration_s = 10.5\n", "integer number of periods"),
]


@pytest.mark.parametrize(("text", "message"), FILE_CASES, ids=[c[0].strip() for c in FILE_CASES])
def test_config_file_mistakes_exit_3_for_run_and_check(text, message, tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    assert main(["run", "--config", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 3
    err = _err(capsys)
    assert message in err and err.startswith("inferctl run: error: ")
    assert main(["config", "--check", str(p)]) == 3
    assert message in _err(capsys)
    assert not (tmp_path / "o").exists()


def test_config_check_valid_file(tmp_path, capsys):
    p = tmp_path / "ok.toml"
    p.write_text("[experiment]\nduration_s = 12.0\nn_realizations = 1\ndetection_duration_s = 0.0\n")
    assert main(["config", "--check", str(p)]) == 0
    cap = capsys.readouterr()
    assert "valid" in cap.out
    assert "warning: experiment.duration_s = 12.0: only 2 periods" in cap.err


def test_out_is_a_file_or_unwritable(tmp_path, capsys, monkeypatch):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", "--out", str(f), "--quiet"]) == 4
    assert "is a file, not a folder" in _err(capsys)
    assert main(["run", "--out", str(f / "sub"), "--quiet"]) == 4
    assert "not a writable folder (a parent of it is a file)" in _err(capsys)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    if os.geteuid() == 0:  # root writes anyway: simulate the kernel's refusal
        def refuse(*_a, **_k):
            raise PermissionError(13, "Permission denied")

        monkeypatch.setattr(outputs.tempfile, "mkstemp", refuse)
    assert main(["run", "--out", str(ro), "--quiet"]) == 4
    assert "is not a writable folder (Permission denied)" in _err(capsys)


def test_debug_shows_the_traceback(capsys):
    assert main(["run", "--seed", "-1", "--debug", "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "ConfigError" in err


def test_internal_error_is_one_line_exit_70(monkeypatch, capsys):
    def boom(_args):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setitem(cli._HANDLERS, "twin", boom)
    assert main(["twin"]) == 70
    err = _err(capsys)
    assert "internal error: ZeroDivisionError: division by zero" in err and "--debug" in err


def test_interrupt_in_process_names_the_stage(monkeypatch, tmp_path, capsys):
    def interrupted(*_a, **_k):
        raise KeyboardInterrupt

    # the graph's own K_exp stage, with a compute that is interrupted (a patched module name
    # would not reach a Stage record that already holds its function)
    stages = tuple(dataclasses.replace(s, compute=interrupted) if s.name == "kexp" else s
                   for s in graph.STAGES)
    monkeypatch.setattr(run_module, "stages_until", lambda until: graph.stages_until(until, stages))
    assert main(["run", "--out", str(tmp_path / "o"), "--until", "kexp"]) == 130
    err = _err(capsys)
    assert "inferctl run: interrupted during K_exp: pilot experiment and tuning; cached stages kept" in err
    assert "K_exp: pilot experiment and tuning: interrupted" in err  # the log line, not "done"
    assert "K_exp: pilot experiment and tuning: done" not in err
    assert not (tmp_path / "o" / "results.json").exists()


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_real_signal(tmp_path):
    """SIGINT to a real ``inferctl run`` during the identification: exit 130, one line."""
    env = {**os.environ, "PYTHONPATH": SRC, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "inferctl.cli.main", "run", "--out", str(out),
                             "--duration", "160", "--until", "identification"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
                            # SIGINT back to default in the child: a suite started in the
                            # background (nohup, `&`) passes SIGINT on as ignored
                            preexec_fn=_default_sigint)  # noqa: PLW1509 - takes no lock
    lines = []
    deadline = time.monotonic() + 120
    assert proc.stderr is not None
    for line in proc.stderr:
        lines.append(line)
        if "control-relevant identification: started" in line:
            time.sleep(0.5)
            proc.send_signal(signal.SIGINT)
            break
        assert time.monotonic() < deadline
    rest = proc.stderr.read()
    rc = proc.wait(timeout=60)
    err = "".join(lines) + rest
    assert rc == 130, err
    assert "Traceback" not in err
    assert "inferctl run: interrupted during control-relevant identification; cached stages kept" in err
    assert "control-relevant identification: interrupted" in err
    assert "identification experiment: done" in err
    # the finished cached stages stay cached
    assert len(list((out / "cache").glob("experiment-*.pkl"))) == 1


def test_twin_command_lists_modes(capsys):
    assert main(["twin"]) == 0
    out = capsys.readouterr().out
    assert "34.70" in out  # mode 3 of the twin (thesis: 35 Hz)
