"""Print the count of non-inferctl exceptions of a counting fuzz run (INFERCTL_FUZZ_COUNT=1)."""

from fuzzing import COUNT_ONLY, FOUND, N_EXAMPLES


def pytest_terminal_summary(terminalreporter):
    if COUNT_ONLY:
        total = sum(FOUND.values())
        terminalreporter.write_line(f"fuzz: {N_EXAMPLES} examples per test, {total} non-inferctl exceptions")
        for what, n in FOUND.most_common():
            terminalreporter.write_line(f"  {n:6d}  {what}")

