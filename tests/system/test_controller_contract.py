"""The bench relies on the controller contract (docs/controller.md) and on nothing else of the shipped
controller: it never imports bench.controller, and a controller command gets exactly ``--bus SPEC``."""
from __future__ import annotations

import ast
import json
import sys
from pathlib import Path

from bench.controller.config import default_config
from bench.cosim.runner import RunOptions, run_scenario
from bench.scenario.loader import Run, load
from support.paths import ROOT

PACKAGE = ROOT / "bench"
SCENARIOS = ROOT / "scenarios"


def _imports(path: Path) -> set[str]:
    """Every module a file imports, relative imports resolved against its package."""
    return _imports_of(path.read_text(), ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1]))


def _imports_of(source: str, package: str) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join([*base, node.module] if node.module else base)
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


def test_nothing_under_cosim_devices_or_scenario_imports_the_shipped_controller():
    files = [f for part in ("cosim", "devices", "scenario") for f in (PACKAGE / part).rglob("*.py")]
    assert len(files) > 15
    offenders = {str(f.relative_to(ROOT)): sorted(m for m in _imports(f) if m.startswith("bench.controller"))
                 for f in files}
    assert {f: m for f, m in offenders.items() if m} == {}


def test_the_import_check_sees_every_way_of_importing_the_controller():
    source = "from ..controller import config\nimport bench.controller.core\nfrom bench import controller\n"
    found = _imports_of(source, "bench.cosim")
    assert {"bench.controller", "bench.controller.config", "bench.controller.core"} <= found
    assert not {m for m in _imports_of("from .lockstep import Lockstep\n", "bench.cosim") if "controller" in m}


def test_the_scenario_default_failsafe_timeout_is_the_shipped_controllers():
    assert Run().sensor_timeout_s == default_config().sensor_timeout_s


def test_a_controller_command_gets_exactly_the_bus_option(tmp_path):
    record = tmp_path / "argv.json"
    script = tmp_path / "controller.py"
    script.write_text(
        "import json, runpy, sys\n"
        f"open({str(record)!r}, 'w').write(json.dumps(sys.argv[1:]))\n"
        "sys.argv = ['bench.controller', *sys.argv[1:]]\n"
        "runpy.run_module('bench.controller', run_name='__main__')\n")
    text = (SCENARIOS / "ball.toml").read_text().replace("duration_s = 624.0", "duration_s = 1.0")
    scenario_path = tmp_path / "ball1.toml"
    scenario_path.write_text(text)
    scenario = load(scenario_path)
    outcome = run_scenario(scenario, RunOptions(out_dir=tmp_path / "run", progress=False, report=False,
                                                controller=f"{sys.executable} {script}"))
    argv = json.loads(record.read_text())
    assert argv[0] == "--bus" and len(argv) == 2 and argv[1] == outcome.summary["bus"]
    assert outcome.summary["error"] is None and outcome.summary["sim_time_s"] == 1.0
    assert outcome.summary["versions"]["controller"] == "udrobot-controller 0.1"     # its GetNodeInfo answer


def test_versions_controller_comes_from_get_node_info_and_stays_unknown_without_an_answer():
    import can

    from bench.canbus import ids
    from bench.cosim.port import BenchPort
    from bench.cosim.startup import ask_node_info

    with can.Bus(interface="virtual", channel="node-info-silent", receive_own_messages=False) as bus:
        port = BenchPort(bus, [ids.NodeId.BENCH], clock=lambda: 0.0)
        assert ask_node_info(port, lambda transfer, t: None, wait_s=0.2) is None
        assert port.frames_sent == 1                        # the request went out
