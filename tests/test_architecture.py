"""The layers, read from the source with :mod:`ast` (lazy imports inside functions included).

``lint-imports`` (pyproject ``[tool.importlinter]``) checks the layer contracts
with the import chain named; this test adds what import-linter does not:
no import cycle at all between modules of ``dpcopt`` and ``formulations``
(a function-level import closes a cycle as surely as a top-level one), and
no ``matplotlib.use`` outside the CLI (a library that picks the backend turns
Jupyter's inline figures off for the rest of the session).
"""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import REPO

ROOTS = ("dpcopt", "formulations")


def _modules() -> dict[str, Path]:
    out = {}
    for root in ROOTS:
        for path in sorted((REPO / root).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Every in-project module ``name`` imports, at any depth of the file."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names
            ]
        else:
            continue
        for t in targets:
            # `import a.b.c` names the deepest module that exists
            while t and t not in modules:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


# The sanctioned upward imports: a result's .plot() imports plotting lazily, as a notebook
# convenience (also listed under ignore_imports in pyproject). Plotting duck-types these
# results and never imports their modules back, so they close no cycle.
SANCTIONED = {
    ("dpcopt.result", "dpcopt.plotting"),
    ("dpcopt.control.result", "dpcopt.plotting.simulation"),
    ("dpcopt.formation.stability", "dpcopt.plotting.formation"),
    ("dpcopt.formation.switching", "dpcopt.plotting.formation"),
}


def _graph(*, sanctioned: bool = False) -> dict[str, set[str]]:
    """Module -> modules it imports; package -> submodule edges kept (a submodule that
    imports its own package's ``__init__`` closes a real cycle)."""
    modules = _modules()
    graph = {n: _imports(n, p, modules) for n, p in modules.items()}
    if not sanctioned:
        graph = {n: {t for t in ts if (n, t) not in SANCTIONED} for n, ts in graph.items()}
    return graph


def test_the_scan_sees_lazy_imports():
    graph = _graph()
    # dpcopt.solve imports dpcopt.validate only inside finish(): the scan must see it
    assert "dpcopt.validate" in graph["dpcopt.solve"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_lazy_imports_included():
    assert _cycles(_graph()) == []


def test_plotting_duck_types_the_result():
    graph = _graph(sanctioned=True)
    assert "dpcopt.plotting" in graph["dpcopt.result"]  # the exception exists
    plotting = [n for n in graph if n.startswith("dpcopt.plotting")]
    assert plotting and not [n for n in plotting if "dpcopt.result" in graph[n]]


def test_formulations_import_only_the_model_layer_of_dpcopt():
    above = ("dpcopt.solve", "dpcopt.compare", "dpcopt.cli", "dpcopt.plotting")
    methods = ("dpcopt.independent", "dpcopt.dpc", "dpcopt.control")
    bad = {
        (n, t)
        for n, ts in _graph().items()
        if n.startswith("formulations")
        for t in ts
        if t == "dpcopt" or t.startswith(above + methods)
    }
    assert bad == set()


def test_no_method_imports_the_front_door():
    methods = ("dpcopt.independent", "dpcopt.dpc", "dpcopt.control", "formulations")
    bad = {
        (n, t)
        for n, ts in _graph().items()
        if n.startswith(methods)
        for t in ts
        if t in ("dpcopt", "dpcopt.solve")
    }
    assert bad == set()


def _calls_matplotlib_use(tree: ast.AST) -> bool:
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            f = node.func
            if (
                f.attr == "use"
                and isinstance(f.value, ast.Name)
                and f.value.id in ("matplotlib", "mpl")
            ):
                return True
    return False


def test_nobody_but_the_cli_picks_a_matplotlib_backend():
    found = set()
    for root in ROOTS:
        for path in (REPO / root).rglob("*.py"):
            rel = path.relative_to(REPO).as_posix()
            if rel.startswith("dpcopt/cli/"):
                continue
            if _calls_matplotlib_use(ast.parse(path.read_text(encoding="utf-8"))):
                found.add(rel)
    assert found == set()
    assert _calls_matplotlib_use(ast.parse("import matplotlib\nmatplotlib.use('Agg')"))
