"""The README's "method as a library" example runs exactly as written, and its numbers hold.

The block between ``<!-- library-example:begin -->`` and ``<!-- library-example:end -->`` in
README.md is executed unchanged (in a fresh namespace, from a temporary folder).  References:

- the guarantee of Sec. 7.2 on the twin: ``J9(truth, K9_RP) <= J_WC(P9, K9_RP)`` (the truth
  lies in the validated set, so its performance cannot exceed the worst case over the set);
- the default run (``tests/reference/default_run.json``, ``robust.guarantee.K9_RP``): the
  shortened experiment (60 + 40 periods instead of 1200, no dense fifth data set, one D-K
  iteration, 20 Lawson iterations) gives both within 10 %: J_WC(K9_RP) spreads by a factor 1.05
  over five noise seeds of the default run (README, "Spread over seeds and kernels"), and the
  shorter, coarser experiment and the single D-K iteration add up to 5 % more (a larger set);
The example fixes the model order at the default run's choice (``identification.order = 13``
of the same reference) instead of scanning orders 5-14, which alone takes minutes.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- library-example:begin -->", "<!-- library-example:end -->"


def readme_example() -> str:
    """The Python code of the fenced block between the markers."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1, "one library example in README.md"
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    m = re.search(r"```python\n(.*?)```", block, re.DOTALL)
    assert m, "the markers enclose a ```python fenced block"
    return m.group(1)


def test_the_example_is_about_fifteen_lines():
    code = [ln for ln in readme_example().splitlines() if ln.strip() and not ln.startswith(" ")]
    assert len(code) <= 20, len(code)
    assert "import inferctl as ic" in readme_example()


@pytest.mark.slow
def test_the_readme_library_example_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(readme_example(), "README.md:library-example", "exec"), {"__name__": "__readme__"})
    text = out.getvalue()
    m = re.search(r"J_WC\(P9, K9_RP\) = ([0-9.]+) >= J9\(truth, K9_RP\) = ([0-9.]+)", text)
    assert m, text
    j_wc, j_truth = float(m.group(1)), float(m.group(2))
    ref = json.loads((ROOT / "tests" / "reference" / "default_run.json").read_text(encoding="utf-8"))
    g = ref["robust"]["guarantee"]["K9_RP"]
    assert ref["identification"]["order"] == 13  # the order the example fixes
    assert j_truth <= j_wc  # the guarantee (Sec. 7.2), as in the default run
    assert g["holds"]
    assert j_wc == pytest.approx(g["J_wc"], rel=0.10)
    assert j_truth == pytest.approx(g["J_truth"], rel=0.10)
