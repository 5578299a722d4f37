"""Copy the benchmark results files into the README (and check that they agree).

A README block::

    <!-- bench:NAME:begin -->
    ...
    <!-- bench:NAME:end -->

holds the contents of ``benchmarks/results/NAME.md`` verbatim, written there by the benchmark
script ``NAME`` (``bench_norms.py`` -> ``norms``, ``bench_mu.py`` -> ``mu``).  This module does
not run benchmarks; it only moves text.

Run: ``python benchmarks/readme_tables.py`` (rewrite README.md in place) or
``python benchmarks/readme_tables.py --check`` (exit 1 and list the blocks that differ).
``tests/test_benchmark_tables.py`` runs the check.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
RESULTS_DIR = ROOT / "benchmarks" / "results"

_MARK = re.compile(r"^<!-- bench:([A-Za-z0-9_-]+):(begin|end) -->[ \t]*$", re.MULTILINE)


class BlockError(ValueError):
    """A README's bench markers are malformed (unbalanced, nested or repeated)."""


def blocks(text: str) -> dict[str, tuple[int, int]]:
    """Map each block name to the ``(start, stop)`` character span of its contents.

    The contents run from just after the begin marker's line to the start of the end marker's
    line.  Raises :class:`BlockError` on an unmatched, nested or repeated marker.
    """
    spans: dict[str, tuple[int, int]] = {}
    open_name, open_at = None, 0
    for m in _MARK.finditer(text):
        name, kind = m.group(1), m.group(2)
        if kind == "begin":
            if open_name is not None:
                raise BlockError(f"bench:{name}:begin inside the open block bench:{open_name}")
            if name in spans:
                raise BlockError(f"bench:{name} appears twice")
            open_name, open_at = name, m.end() + 1
        else:
            if open_name != name:
                raise BlockError(f"bench:{name}:end without its begin marker")
            spans[name] = (min(open_at, m.start()), m.start())
            open_name = None
    if open_name is not None:
        raise BlockError(f"bench:{open_name}:begin without its end marker")
    return spans


def read_result(name: str, results_dir: Path = RESULTS_DIR) -> str:
    """The contents of ``results_dir/NAME.md``, newline-terminated."""
    path = results_dir / f"{name}.md"
    if not path.is_file():
        raise FileNotFoundError(f"README block bench:{name} has no results file {path}")
    return path.read_text().rstrip("\n") + "\n"


def render(text: str, results_dir: Path = RESULTS_DIR) -> str:
    """``text`` with every bench block's contents replaced by its results file."""
    out, pos = [], 0
    for name, (start, stop) in sorted(blocks(text).items(), key=lambda kv: kv[1][0]):
        out += [text[pos:start], read_result(name, results_dir)]
        pos = stop
    out.append(text[pos:])
    return "".join(out)


def drift(text: str, results_dir: Path = RESULTS_DIR) -> list[str]:
    """One message per README block that differs from its results file, or per file not shown."""
    spans = blocks(text)
    msgs = []
    for name, (start, stop) in spans.items():
        try:
            want = read_result(name, results_dir)
        except FileNotFoundError as exc:
            msgs.append(str(exc))
            continue
        if text[start:stop] != want:
            msgs.append(f"README block bench:{name} differs from {results_dir / (name + '.md')}")
    msgs += [f"{p} is not shown in the README (no block bench:{p.stem})"
             for p in sorted(results_dir.glob("*.md")) if p.stem not in spans]
    return msgs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only report differences (exit 1)")
    ap.add_argument("--readme", type=Path, default=README)
    args = ap.parse_args(argv)
    text = args.readme.read_text()
    if args.check:
        msgs = drift(text)
        for m in msgs:
            print(m)
        return 1 if msgs else 0
    new = render(text)
    if new != text:
        args.readme.write_text(new)
        print(f"updated {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
