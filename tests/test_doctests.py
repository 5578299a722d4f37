"""The ``Examples`` sections of the public entry points run as doctests.

Every module of the package whose docstrings contain ``>>>`` is collected; each example's
expected output is the reference (closed forms or the thesis's values, stated in the example).
"""

import doctest
import importlib
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "inferctl"


def _modules_with_examples() -> list[str]:
    out = []
    for path in sorted(PKG.rglob("*.py")):
        if ">>> " in path.read_text(encoding="utf-8"):
            parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out.append(".".join(parts))
    return out


MODULES = _modules_with_examples()


def test_the_entry_points_have_examples():
    for mod in ("inferctl.pipeline.run", "inferctl.experiment.multisine", "inferctl.experiment.datasets",
                "inferctl.plant.twin", "inferctl.design.kexp", "inferctl.design.nominal"):
        assert mod in MODULES, mod


@pytest.mark.parametrize("module", MODULES)
def test_doctests(module, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(module)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    tests = [t for t in finder.find(mod, module) if t.examples]
    assert tests, f"{module} contains '>>> ' but no doctest was found"
    for t in tests:
        runner.run(t)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples failed in {module}"
