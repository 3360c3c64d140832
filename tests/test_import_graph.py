"""The bench package has no import circle, and its layers import one way: down.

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


#: The layers of the bench, lowest first: a module may import its own layer and those below it,
#: never one above.  A name is a module or a package (with everything in it); a new package gets
#: a place here, where what it imports puts it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("bench", "bench.errors", "bench.tables", "bench.params", "bench.shipped", "bench.events"),
    ("bench.canbus",),
    ("bench.t200",),                                    # the thruster's curves (the controller's, the ESCs')
    ("bench.fmu", "bench.twin"),
    ("bench.controller",),                              # the unit under test (a process of its own)
    ("bench.telemetry", "bench.metrics"),               # the data model: telemetry.csv and what is computed of it
    ("bench.scenario",),
    ("bench.recorded",),                                # a CAN log read back as a run (read_log, RecordedRun)
    ("bench.calibration",),                             # the calibration record and the paper's numbers
    ("bench.devices",),
    ("bench.pool",),
    ("bench.pilot",),
    ("bench.hil",),
    ("bench.report",),
    ("bench.cosim",),                                   # one run: the lockstep exchange and the run's lifecycle
    ("bench.recorded.judge", "bench.recorded.command", "bench.recorded.plots"),   # bench judge: a log as a run
    ("bench.recorded.recording", "bench.recorded.replay", "bench.recorded.keys", "bench.recorded.identify",
     "bench.recorded.outputs"),                         # the plant open loop on a log, and the fit to it
    ("bench.sweep",),
    ("bench.recorded.commands",),                       # bench replay, bench identify (on the sweep's engines)
    ("bench.compare",),                                 # bench compare: a log flown again over seeds (a sweep)
    ("bench.calibrate",),                               # the bench calibrate command
    ("bench.benchmarks", "bench.reference", "bench.cli", "bench.api", "bench.pytest_plugin"),
)


def layer_of(module: str) -> int:
    """The rank of ``module``: that of the longest name of :data:`LAYERS` it is or lies in."""
    best, rank = "", None
    for i, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > len(best):
                best, rank = name, i
    if rank is None:
        raise LookupError(f"{module}: in no layer of LAYERS (tests/test_import_graph.py): give its package a place")
    return rank


def upward_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Every (importer, imported) pair where the imported module sits in a higher layer."""
    return sorted((a, b) for a, deps in graph.items() for b in deps if layer_of(b) > layer_of(a))


def test_every_module_of_the_bench_has_a_layer():
    for name in import_graph():
        layer_of(name)


def test_the_layers_import_one_way_down():
    assert upward_imports(import_graph()) == []


def test_the_rank_check_finds_an_upward_import(tmp_path):
    """A scenario module that imports the report (as scenario loading once did, for the metric names)."""
    pkg = tmp_path / "bench"
    (pkg / "scenario").mkdir(parents=True)
    (pkg / "report").mkdir()
    for path in (pkg / "__init__.py", pkg / "scenario" / "__init__.py", pkg / "report" / "__init__.py"):
        path.write_text("")
    (pkg / "scenario" / "loader.py").write_text("def names():\n    from ..report import plots\n")
    (pkg / "report" / "plots.py").write_text("from ..scenario import loader\n")
    assert upward_imports(import_graph(pkg)) == [("bench.scenario.loader", "bench.report"),
                                                 ("bench.scenario.loader", "bench.report.plots")]


#: Modules that ``bench run``'s path up to the report must not import (plots, statistics, a cluster).
HEAVY = ("matplotlib", "scipy", "distributed", "dask", "pandas")

IMPORT_SET = """
import sys
import bench.cli, bench.cosim.runner, bench.cosim.master, bench.cosim.recorder, bench.cosim.verdict
from bench.scenario.loader import load
from bench.scenario.resolve import resolve_scenario
for name in ("ball", "bottle", "plant", "faults/esc_dead"):
    load(resolve_scenario(name))
print(" ".join(sorted({m.split(".")[0] for m in sys.modules})))
"""


def test_the_run_path_imports_no_plotting_nor_statistics_library():
    """Scenario loading, the master, the recorder and the verdict: what ``bench run`` imports before its
    report (a fresh interpreter: the test process has imported everything already)."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", IMPORT_SET], capture_output=True, text=True, timeout=120, check=True)
    top = set(out.stdout.split())
    assert "bench" in top and "numpy" in top
    assert sorted(top & set(HEAVY)) == []


def test_scenario_loading_works_without_matplotlib():
    """An interpreter where matplotlib cannot be imported still loads and checks the shipped scenarios."""
    import subprocess
    import sys

    blocked = "import sys\nsys.modules['matplotlib'] = None\n" + IMPORT_SET
    out = subprocess.run([sys.executable, "-c", blocked], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "bench" in out.stdout.split()
