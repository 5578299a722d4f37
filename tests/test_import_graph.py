"""The package's import graph: no cycles, and lower layers never import upper ones.

The graph is built from the source with :mod:`ast` (module-level imports only; imports under
``if TYPE_CHECKING:`` do not run and are left out), so the test needs no import of the
package.  Layers, bottom to top (CONVENTIONS.md, "data flows one way"):
base (``_io``, ``_version``, ``_checks``, ``_threads``, ``_pickling``, ``_parallel``, ``errors``,
``config``) < ``lti`` < ``plant``,
``experiment`` < ``design`` < ``identify`` < ``validate`` < ``robust`` < ``report`` <
``pipeline`` < ``cli``; the facade ``inferctl/__init__.py`` sits above all and is imported by
no module.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "inferctl"

LAYERS = {
    "_io": 0, "_version": 0, "_checks": 0, "_threads": 0, "_paths": 0, "errors": 0, "config": 0,
    "_pickling": 0, "_parallel": 0,
    "lti": 1,
    "plant": 2, "experiment": 2,
    "design": 3,
    "identify": 4,
    "validate": 5,
    "robust": 6,
    "report": 7,
    "pipeline": 8,
    "cli": 9,
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in PKG.rglob("*.py")}


def _is_type_checking(node: ast.stmt) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _top_level_imports(tree: ast.Module) -> list[ast.stmt]:
    """Import statements that run at import time (module body, incl. try/if blocks)."""
    out: list[ast.stmt] = []
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append(node)
        elif isinstance(node, (ast.If, ast.Try)) and not _is_type_checking(node):
            for block in ("body", "orelse", "finalbody", "handlers"):
                for child in getattr(node, block, []):
                    stack.extend(child.body if isinstance(child, ast.ExceptHandler) else [child])
    return out


def _targets(node: ast.stmt, here: str, is_pkg: bool) -> set[str]:
    """inferctl modules an import statement loads (the named module or its submodules)."""
    names: set[str] = set()
    if isinstance(node, ast.Import):
        names = {a.name for a in node.names}
    elif isinstance(node, ast.ImportFrom):
        if node.level:
            base = here.split(".")
            base = base if is_pkg else base[:-1]
            base = base[: len(base) - (node.level - 1)]
            mod = ".".join([*base, node.module] if node.module else base)
        else:
            mod = node.module or ""
        for a in node.names:
            sub = f"{mod}.{a.name}"
            names.add(sub if sub in MODULES else mod)
    return {n for n in names if n == "inferctl" or n.startswith("inferctl.")}


def _graph() -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        is_pkg = path.name == "__init__.py"
        deps: set[str] = set()
        for node in _top_level_imports(tree):
            deps |= _targets(node, name, is_pkg)
        graph[name] = {d for d in deps if d in MODULES and d != name}
    return graph


GRAPH = _graph()


def _layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1:
        return 100  # the facade
    if parts[1] not in LAYERS:
        pytest.fail(f"module {module} is in no layer; add {parts[1]!r} to LAYERS")
    return LAYERS[parts[1]]


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle as a list of modules (depth-first search with colours), or None."""
    colour = dict.fromkeys(graph, 0)
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        colour[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if colour[m] == 1:
                return [*stack[stack.index(m):], m]
            if colour[m] == 0 and (cyc := visit(m)) is not None:
                return cyc
        stack.pop()
        colour[n] = 2
        return None

    for n in sorted(graph):
        if colour[n] == 0 and (cyc := visit(n)) is not None:
            return cyc
    return None


def test_graph_is_not_empty():
    # the pipeline imports the stage graph, the graph imports the stage modules
    assert "inferctl.pipeline.graph" in GRAPH["inferctl.pipeline.run"]
    assert len(GRAPH) > 50


def test_no_import_cycles():
    assert _find_cycle(GRAPH) is None, " -> ".join(_find_cycle(GRAPH) or [])


def test_cycle_finder_finds_a_planted_cycle():
    planted = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}
    assert _find_cycle(planted) == ["a", "b", "c", "a"]


def test_lower_layers_never_import_upper_ones():
    bad = [f"{a} -> {b}" for a, deps in GRAPH.items() for b in deps if _layer(b) > _layer(a)]
    assert not bad, "\n".join(sorted(bad))


def test_no_module_imports_the_facade():
    bad = [a for a, deps in GRAPH.items() if "inferctl" in deps]
    assert not bad, bad


#: TEMPORARY (issue 7): modules of other helpers without ``__all__`` yet; remove as they comply.
PENDING_ALL: frozenset[str] = frozenset()


def _has_all(path: Path) -> bool:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return any(isinstance(n, (ast.Assign, ast.AnnAssign)) and "__all__" in ast.unparse(n).split("=")[0]
               for n in tree.body)


def test_every_module_declares_all():
    missing = sorted(m for m, p in MODULES.items()
                     if not _has_all(p) and m not in PENDING_ALL)
    assert not missing, missing
    fixed = sorted(m for m in PENDING_ALL if m in MODULES and _has_all(MODULES[m]))
    assert not fixed, f"remove from PENDING_ALL: {fixed}"


def _all_names(path: Path) -> list[str]:
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "__all__" for t in node.targets):
            return list(ast.literal_eval(node.value))
    return []


#: TEMPORARY (issue 7): public names equal to a submodule's name (owned by other helpers): the
#: function replaces the module as the package attribute, so ``import inferctl.validate.gssv as m``
#: gives the function.  Rename the module (e.g. ``gssv.py`` -> ``structured.py``) or drop the
#: re-export, then remove the entry.
PENDING_SHADOWS: frozenset[str] = frozenset()


def test_no_public_name_shadows_a_submodule():
    # ``from inferctl.design import hinfsyn`` must give the module: a function of the same name
    # in the package's __all__ would replace the package attribute
    bad = []
    for init in PKG.rglob("__init__.py"):
        children = {p.stem for p in init.parent.glob("*.py")} | {
            p.name for p in init.parent.iterdir() if (p / "__init__.py").is_file()}
        bad += [f"{_module_name(init)}.{n}" for n in _all_names(init) if n in children]
    assert not sorted(set(bad) - PENDING_SHADOWS), sorted(set(bad) - PENDING_SHADOWS)
    assert not sorted(PENDING_SHADOWS - set(bad)), "remove from PENDING_SHADOWS (fixed)"
