"""Every public name of every subpackage has a numpydoc docstring.

A public name is one listed in a subpackage's ``__all__`` (and the package's own).  Functions
need a ``Parameters`` section that documents each argument of the signature (``a, b : type``
documents both) and a ``Returns`` section unless annotated ``-> None``; classes need a
``Parameters`` or ``Attributes`` section.  The idea follows python-control's docstring test
(control/tests/docstrings_test.py: look for undocumented arguments in every public function);
the code is ours and parses the sections directly, without numpydoc.
"""

import importlib
import importlib.util
import inspect
import re

import pytest

SUBPACKAGES = ("inferctl", "inferctl.lti", "inferctl.plant", "inferctl.experiment",
               "inferctl.design", "inferctl.identify", "inferctl.validate", "inferctl.robust",
               "inferctl.pipeline", "inferctl.report", "inferctl.cli")

#: TEMPORARY: public names of packages owned by other helpers whose docstrings do not comply
#: yet (issue 7).  Remove entries as they are fixed; the test fails if an entry passes.
PENDING_OTHER_HELPERS: frozenset[str] = frozenset()
#: TEMPORARY: subpackages of other helpers without ``__all__`` yet (issue 7).
PENDING_WITHOUT_ALL: frozenset[str] = frozenset({"inferctl.lti"})

_HEADING = re.compile(r"^\s*([A-Z][A-Za-z ]+)\n\s*-{3,}\s*$", re.MULTILINE)


def sections(doc: str) -> dict[str, str]:
    """``{heading: body}`` of a numpydoc docstring."""
    doc = inspect.cleandoc(doc)
    marks = list(_HEADING.finditer(doc))
    out = {}
    for k, m in enumerate(marks):
        end = marks[k + 1].start() if k + 1 < len(marks) else len(doc)
        out[m.group(1).strip()] = doc[m.end():end]
    return out


def documented_names(body: str) -> set[str]:
    """Names of the entries ``name : type`` / ``a, b : type`` / ``name`` of a section."""
    names: set[str] = set()
    for line in body.splitlines():
        if not line or line[0].isspace():
            continue
        head = line.split(" : ")[0]
        names |= {n.strip().lstrip("*") for n in head.split(",")}
    return names


def problems(obj: object) -> list[str]:
    """What is missing in the docstring of ``obj`` (empty if it complies)."""
    doc = inspect.getdoc(obj) if inspect.isclass(obj) else obj.__doc__
    if not doc:
        return ["no docstring"]
    secs = sections(doc)
    if inspect.isclass(obj):
        if issubclass(obj, BaseException):
            return []
        return [] if ("Parameters" in secs or "Attributes" in secs) else [
            "class without a Parameters or Attributes section"]
    out = []
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
    if params:
        if "Parameters" not in secs:
            out.append("no Parameters section")
        else:
            missing = {p.name for p in params} - documented_names(secs["Parameters"])
            if missing:
                out.append(f"undocumented arguments {sorted(missing)}")
    ret = sig.return_annotation
    if ret not in (None, "None") and "Returns" not in secs and "Yields" not in secs:
        out.append("no Returns section")
    return out


def _public(pkg: str) -> list[tuple[str, object]]:
    mod = importlib.import_module(pkg)
    out = []
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            out.append((f"{pkg}.{name}", obj))
    return out


def _existing() -> list[str]:
    return [p for p in SUBPACKAGES if importlib.util.find_spec(p) is not None]


def test_section_parser_on_a_known_docstring():
    def f(a, b, *, c=1):
        """Do it.

        Parameters
        ----------
        a, b : float
            Inputs.

        Returns
        -------
        float
            The sum.
        """

    def g(a, c):
        """Do it.

        Parameters
        ----------
        a : float
            Input.
        """

    assert problems(f) == ["undocumented arguments ['c']"]
    assert problems(g) == ["undocumented arguments ['c']", "no Returns section"]


@pytest.mark.parametrize("pkg", _existing())
def test_every_public_name_has_a_numpydoc_docstring(pkg):
    mod = importlib.import_module(pkg)
    if pkg in PENDING_WITHOUT_ALL and not hasattr(mod, "__all__"):
        pytest.skip(f"{pkg} has no __all__ yet (PENDING_WITHOUT_ALL)")
    assert hasattr(mod, "__all__"), f"{pkg} has no __all__"
    bad = {q: problems(obj) for q, obj in _public(pkg)}
    bad = {q: p for q, p in bad.items() if p}
    failing = {q: p for q, p in bad.items() if q not in PENDING_OTHER_HELPERS}
    assert not failing, "\n".join(f"{q}: {'; '.join(p)}" for q, p in sorted(failing.items()))
    fixed = sorted(q for q in PENDING_OTHER_HELPERS if q.rsplit(".", 1)[0] == pkg and q not in bad)
    assert not fixed, f"remove from PENDING_OTHER_HELPERS (now documented): {fixed}"
