"""The bench package has no import circle.

The rule: every ``import`` of a module of ``bench`` counts, at the top of a module or inside a
function.  The package imports many modules lazily (inside the command functions of cli.py,
the benchmarks), to start fast; a lazy import delays a module, it does not make a circle
harmless (the old ``cli.py`` <-> ``benchmarks/`` circle through ``resolve_scenario`` was one).
Importing ``a.b.c`` also runs the packages ``a.b`` and ``a``, so those count too, except a
module's own parent packages (a submodule importing its package is how packages work).
"""
from __future__ import annotations

import ast
from pathlib import Path

BENCH = Path(__file__).resolve().parent.parent / "bench"


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def ancestors(name: str) -> set[str]:
    parts = name.split(".")
    return {".".join(parts[:i]) for i in range(1, len(parts))}


def imported(module: str, is_package: bool, node: ast.AST, known: set[str]) -> set[str]:
    """The modules of ``known`` that one import statement runs."""
    if isinstance(node, ast.Import):
        names = {alias.name for alias in node.names}
    elif isinstance(node, ast.ImportFrom):
        if node.level:
            base = module.split(".")[: len(module.split(".")) - node.level + is_package]
            prefix = ".".join(base + ([node.module] if node.module else []))
        else:
            prefix = node.module or ""
        names = {f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in known else prefix for a in node.names}
    else:
        return set()
    runs = {n for name in names for n in {name, *ancestors(name)}}
    return {n for n in runs if n in known}


def import_graph(root: Path = BENCH) -> dict[str, set[str]]:
    files = {module_name(p, root): p for p in root.rglob("*.py")}
    known = set(files)
    graph = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        deps = set().union(*(imported(name, path.name == "__init__.py", n, known) for n in ast.walk(tree)))
        graph[name] = deps - {name} - ancestors(name)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_bench_package_has_no_import_circle():
    graph = import_graph()
    assert "bench.cli" in graph and "bench.scenario.resolve" in graph["bench.cli"]
    assert circles(graph) == []


def test_the_check_finds_a_circle_through_a_lazy_import(tmp_path):
    """The old circle: cli imports benchmarks, which imports run lazily, which imports cli lazily."""
    pkg = tmp_path / "bench"
    (pkg / "benchmarks").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "cli.py").write_text("from .benchmarks import BENCHMARKS\n")
    (pkg / "benchmarks" / "__init__.py").write_text("def _run():\n    from . import run\nBENCHMARKS = {}\n")
    (pkg / "benchmarks" / "run.py").write_text("def run():\n    from ..cli import resolve_scenario\n")
    assert circles(import_graph(pkg)) == [["bench.benchmarks", "bench.benchmarks.run", "bench.cli"]]


def reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module that importing ``start`` runs, through any chain of imports."""
    seen, todo = set(), [start]
    while todo:
        for dep in graph[todo.pop()] - seen:
            seen.add(dep)
            todo.append(dep)
    return seen


def test_the_boundaries_between_the_controller_the_bench_and_the_shared_table_validator():
    """The controller is a separate process (the unit under test): the bench's cosim, devices and
    scenario packages import nothing of it, and it nothing of the scenario package; what both
    need to read TOML tables is bench.tables, which imports nothing of the bench but its errors."""
    graph = import_graph()
    assert reachable(graph, "bench.tables") <= {"bench", "bench.errors"}
    for name in graph:
        if name.split(".")[:2] in (["bench", "cosim"], ["bench", "devices"], ["bench", "scenario"]):
            assert not any(m.startswith("bench.controller") for m in reachable(graph, name)), name
        if name.startswith("bench.controller"):
            assert not any(m.startswith("bench.scenario") for m in reachable(graph, name)), name
    assert "bench.tables" in reachable(graph, "bench.controller.config")
    assert "bench.tables" in reachable(graph, "bench.scenario.schema")
