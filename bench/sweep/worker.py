"""What a worker does for one run: the scenario, the co-simulation, the files back.

:func:`execute` runs in a worker process (the local pool's, or a Dask
worker's); it never raises: a run that aborts, and a bench error, come back as
a result with verdict "error", so that one run never stops the sweep.  With
``task.out_dir`` None (a Dask cluster, whose workers may be other machines)
the run goes to a temporary folder and its files come back in the result.
"""
from __future__ import annotations

import contextlib
import io
import os
import shutil
import socket
import tempfile
import time
import tomllib
import traceback
from dataclasses import dataclass
from pathlib import Path

from ..canbus.wait import SPIN_ENV

#: Files of a run that travel back from a remote worker (the plots go into report.html, which is self-contained).
SHIPPED = ("summary.json", "telemetry.csv", "bus.log", "controller.log", "report.html", "junit.xml", "bench-error.txt",
           "depth.png", "attitude.png", "thrusters.png", "path.png")


@dataclass(frozen=True)
class Task:
    """One run for a worker (picklable: plain values only)."""

    run_id: str
    scenario_toml: str              # the resolved scenario (seed included)
    out_dir: str | None             # write here; None: a temporary folder, files shipped back
    reports: bool = False           # the run's plots and report.html (summary.json and junit.xml always)
    spin_s: float | None = None     # the lockstep busy-poll for this run (see bench.canbus.wait); None: unchanged
    fmu_path: str | None = None     # the plant FMU on the worker's file system
    fmu_bytes: bytes | None = None  # or the FMU itself, for workers without a compiler


def execute(task: Task) -> dict:
    """Run one task; the result has ``summary`` (None if the run could not start), ``error``, ``files``."""
    if task.spin_s is not None:
        os.environ[SPIN_ENV] = repr(task.spin_s)          # this process and its controller process
    t0 = time.perf_counter()
    if task.out_dir is not None:
        return _run(task, Path(task.out_dir), t0, ship=False)
    with tempfile.TemporaryDirectory(prefix=f"sweep-{task.run_id}-") as tmp:
        return _run(task, Path(tmp), t0, ship=True)


def _run(task: Task, out: Path, t0: float, ship: bool) -> dict:
    from ..cosim.runner import RunOptions, run_scenario
    from ..scenario.loader import from_document

    result = {"run_id": task.run_id, "summary": None, "error": None, "interrupted": False, "files": None,
              "worker": f"{socket.gethostname()}:{os.getpid()}"}
    if out.exists():                         # what an earlier attempt left (its worker was lost)
        shutil.rmtree(out)
    out.mkdir(parents=True)
    scenario_file = out / "scenario.toml"
    scenario_file.write_text(task.scenario_toml)
    fmu = task.fmu_path
    if task.fmu_bytes is not None:
        fmu = str(out.parent / f"{out.name}-plant.fmu")
        Path(fmu).write_bytes(task.fmu_bytes)
    try:
        scenario = from_document(tomllib.loads(task.scenario_toml), scenario_file)
        with contextlib.redirect_stdout(io.StringIO()):     # the bounds table: the sweep prints its own
            outcome = run_scenario(scenario, RunOptions(out_dir=out, progress=False, report=task.reports,
                                                        fmu=Path(fmu) if fmu else None))
        result["summary"] = outcome.summary
        result["error"] = outcome.summary.get("error")
        result["interrupted"] = str(result["error"] or "").startswith("interrupted")
    except KeyboardInterrupt:
        result.update(error="interrupted", interrupted=True)
    except Exception as exc:                  # bad input of one run, or a bench bug: an error of this run
        result["error"] = f"{type(exc).__name__}: {exc}"
        (out / "bench-error.txt").write_text(traceback.format_exc())
    finally:
        if task.fmu_bytes is not None:
            Path(fmu).unlink(missing_ok=True)
    result["wall_time_s"] = time.perf_counter() - t0
    if ship:
        result["files"] = {name: (out / name).read_bytes() for name in SHIPPED if (out / name).exists()}
    return result
