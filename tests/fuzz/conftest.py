"""Print the count of non-inferctl exceptions of a counting fuzz run (INFERCTL_FUZZ_COUNT=1)."""

from fuzzing import COUNT_ONLY, FOUND, N_EXAMPLES


def pytest_terminal_summary(terminalreporter):
    if COUNT_ONLY:
        total = sum(FOUND.values())
        terminalreporter.write_line(f"fuzz: {N_EXAMPLES} examples per test, {total} non-inferctl exceptions")
        for what, n in FOUND.most_common():
            terminalreporter.write_line(f"  {n:6d}  {what}")


import pytest  # noqa: E402

import inferctl.cli.main as _cli  # noqa: E402
from inferctl.pipeline.run import RunResult  # noqa: E402


@pytest.fixture(scope="session")
def monkeypatch_session():
    """Stub ``run_pipeline`` in the CLI: the fuzz checks validation, never computes."""
    mp = pytest.MonkeyPatch()

    def fake_run(cfg, out, **_kw):
        return RunResult(out / "report.html", out / "results.json", (), (), {}, ())

    mp.setattr(_cli, "run_pipeline", fake_run)
    yield mp
    mp.undo()
