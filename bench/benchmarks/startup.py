"""What a short run costs before and after its loop: ``bench benchmark startup``.

Times the whole ``bench run ball --set scenario.duration_s=1`` command (a fresh process, as a user
types it) without the report (``--no-report``) and with it, and splits the first from the run's own
``counters`` in summary.json and a probe process started the same way:

* interpreter and imports: a fresh interpreter importing what ``bench run`` imports before the run;
* scenario: loading ``ball`` (the probe, after its imports);
* FMU: the build check and loading the plant (counters.startup_wall_s.fmu_loaded);
* controller ready: the wait for the controller's NodeStatus and GetNodeInfo after the FMU is loaded
  (the controller process starts first and boots while the bench loads the FMU);
* first step, the rest of the loop (counters.loop_wall_s), teardown (the controller stopped, the
  files closed: counters.teardown_wall_s);
* report: what ``bench report`` takes (the plots, report.html, junit.xml: counters.report_wall_s);
* other: the rest of the command's wall time (the bus check, summary.json, the interpreter's exit).

With it, the CPU time of the command's processes: on a shared machine the wall time grows with the
load, the CPU time much less (the controller boots on the other core: the CPU time may exceed the
wall time).
"""
from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_PROBE = """
import time
t0 = time.perf_counter()
import bench.cli, bench.cosim.runner, bench.scenario.loader
from bench.scenario.resolve import resolve_scenario
t1 = time.perf_counter()
bench.scenario.loader.load(resolve_scenario("ball"))
print(t1 - t0, time.perf_counter() - t1)
"""


def _command(out: Path, report: bool) -> tuple[float, float, dict]:
    """The whole ``bench run`` of a 1 s ball into ``out``: its wall time, the CPU time of its processes
    (the bench's and the controller's) and summary.json's counters."""
    argv = [sys.executable, "-m", "bench.cli", "run", "ball", "--set", "scenario.duration_s=1", "-q", "--out", str(out)]
    cpu0, t0 = _children_cpu(), time.perf_counter()
    subprocess.run(argv + ([] if report else ["--no-report"]), stdout=subprocess.DEVNULL, check=False, timeout=120)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    return wall, cpu, json.loads((out / "summary.json").read_text())["counters"]


def _children_cpu() -> float:
    """User and system CPU time of the ended child processes and theirs (s)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _probe() -> tuple[float, float, float]:
    """An empty interpreter's wall time; the imports and the scenario load of a fresh one."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    bare = time.perf_counter() - t0
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True).stdout.split()
    return bare, float(out[0]), float(out[1])


def split(no_report_wall: float, counters: dict, bare: float, imports: float, scenario: float) -> dict:
    """The parts of one ``--no-report`` command (s), summing to its wall time."""
    phases = counters.get("startup_wall_s", {})
    fmu = phases.get("fmu_loaded", 0.0)
    ready = max(0.0, phases.get("controller_ready", fmu) - fmu)
    first = phases.get("first_step", 0.0)
    loop = max(0.0, counters.get("loop_wall_s", 0.0) - first)
    parts = {"interpreter and imports": bare + imports, "scenario": scenario, "FMU": fmu, "controller ready": ready,
             "first step": first, "loop (the other steps)": loop, "teardown": counters.get("teardown_wall_s", 0.0)}
    parts["other"] = max(0.0, no_report_wall - sum(parts.values()))
    return parts


def measure(passes: int = 3) -> dict:
    """``passes`` of (probe, command without report, command with report); the least of each figure."""
    figures: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        for k in range(passes):
            bare, imports, scenario = _probe()
            wall, cpu, counters = _command(Path(tmp) / f"plain-{k}", report=False)
            with_report, _, counters_r = _command(Path(tmp) / f"report-{k}", report=True)
            parts = split(wall, counters, bare, imports, scenario)
            parts["whole command, --no-report"] = wall
            parts["its CPU time (both processes)"] = cpu
            parts["report"] = counters_r.get("report_wall_s", 0.0)
            parts["whole command, with the report"] = with_report
            parts["controller ready after its start"] = counters.get("startup_wall_s", {}).get("controller_ready", 0.0)
            for key, value in parts.items():
                figures.setdefault(key, []).append(value)
    return {key: min(values) for key, values in figures.items()} | {"passes": passes, "load": os.getloadavg()[0]}


def run(passes: int = 3) -> dict:
    figures = measure(passes)
    print(f"startup  bench run ball --set scenario.duration_s=1, the least of {passes} passes "
          f"(load average {figures['load']:.1f}):")
    for key, value in figures.items():
        if key not in ("passes", "load"):
            print(f"startup    {key:34s} {value:6.3f} s")
    return figures
