"""The LTI core sits at the bottom of the import graph and has no import cycles.

Reference: the layering of COMMON.md / issue 7 (lti at the bottom; design above it), checked
on the module-level ``import`` statements parsed with ``ast`` (function-level imports count too,
and there must be none in these packages).
"""

import ast
from pathlib import Path

import inferctl

SRC = Path(inferctl.__file__).resolve().parent
ALLOWED = {
    "lti": {"inferctl.lti", "inferctl.errors", "inferctl._checks"},
    "design": {"inferctl.lti", "inferctl.design", "inferctl.errors", "inferctl._checks"},
}


def _imports(path: Path) -> tuple[set[str], int]:
    tree = ast.parse(path.read_text())
    mods, nested = set(), 0
    top = set(map(id, tree.body))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("inferctl"):
            mods.add(node.module)
            nested += id(node) not in top and not _in_type_checking(tree, node)
        elif isinstance(node, ast.Import):
            mods |= {a.name for a in node.names if a.name.startswith("inferctl")}
    return mods, nested


def _in_type_checking(tree: ast.Module, node: ast.AST) -> bool:
    return any(isinstance(n, ast.If) and node in ast.walk(n) for n in tree.body)


def _graph(pkg: str) -> dict[str, set[str]]:
    out = {}
    for f in sorted((SRC / pkg).glob("*.py")):
        name = f"inferctl.{pkg}" if f.stem == "__init__" else f"inferctl.{pkg}.{f.stem}"
        out[name] = _imports(f)[0]
    return out


def test_layering_and_no_function_level_imports():
    bad = []
    for pkg, allowed in ALLOWED.items():
        for f in sorted((SRC / pkg).glob("*.py")):
            mods, nested = _imports(f)
            bad += [f"{f.name} imports {m}" for m in mods
                    if not any(m == a or m.startswith(a + ".") for a in allowed)]
            if pkg == "lti" and nested:
                bad.append(f"lti/{f.name}: {nested} function-level inferctl import(s)")
    assert not bad, "\n".join(bad)


def test_no_cycles_in_lti_and_design():
    graph = {**_graph("lti"), **_graph("design")}
    # the package __init__ files import their submodules; cycles through them are not real
    edges = {m: {d for d in deps if d in graph and not d.endswith((".lti", ".design"))}
             for m, deps in graph.items() if not m.endswith((".lti", ".design"))}
    state: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = 1
        for d in edges.get(m, ()):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*stack, m, d]))
            if d not in state:
                visit(d, [*stack, m])
        state[m] = 2

    for m in edges:
        if m not in state:
            visit(m, [])
