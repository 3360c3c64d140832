"""``bench sweep``: expand, run on an engine, collect, judge; every finished run is kept.

After each finished run the sweep writes that run's ``result.json`` and a new
``sweep.json``, so that an interruption (SIGINT, SIGTERM, a lost machine)
leaves every finished run's files and a valid ``sweep.json`` of what finished.
``--resume`` skips the runs whose ``result.json`` carries the hash of their
resolved scenario.
"""
from __future__ import annotations

import datetime
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import EXIT_ABORTED, EXIT_FAIL, EXIT_PASS, BadInput
from ..tomlwrite import dumps
from .engines import engine
from .plan import RunPlan, expand
from .progress import SweepProgress
from .results import (load_sweep_json, not_judging, requirement_text, run_record, write_junit, write_runs_csv,
                      write_sweep_json)
from .spec import Sweep
from .stats import Requirement
from .worker import Task

#: Each run, once more if its worker was lost.
MAX_ATTEMPTS = 2


def default_workers(cores: int | None = None) -> int:
    """Runs at once on this machine by default: one per core (see ``bench benchmark sweep``)."""
    return max(1, cores or os.cpu_count() or 1)


@dataclass(frozen=True)
class SweepOptions:
    out_dir: Path | None = None
    workers: int | None = None          # None: default_workers()
    cluster: str | None = None          # None: the local pool; "local" or "tcp://HOST:PORT": Dask
    resume: bool = False
    fmu: Path | None = None
    progress: bool = True
    spin_s: float | None = None         # the lockstep spin of every run (bench.canbus.wait); None: as set (none)


@dataclass(frozen=True)
class SweepOutcome:
    exit_status: int
    out_dir: Path
    doc: dict


def _out_dir(sweep: Sweep, options: SweepOptions) -> Path:
    if options.out_dir is not None:
        out = Path(options.out_dir)
    elif options.resume:
        raise BadInput("--resume needs --out DIR: the folder of the sweep to finish")
    else:
        out = Path("runs") / f"sweep-{sweep.name}-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    if (out / "sweep.json").exists() and not options.resume:
        raise BadInput(f"{out}: holds a sweep already (--resume to finish it, or another --out)")
    return out


def _finished(plan: RunPlan, run_dir: Path) -> dict | None:
    """The record of a run already complete in ``run_dir`` (its hash matches), else None."""
    try:
        record = json.loads((run_dir / "result.json").read_text())
    except (OSError, ValueError):
        return None
    return record if record.get("hash") == plan.hash and (run_dir / "summary.json").exists() else None


def _scenario_text(sweep: Sweep, plan: RunPlan) -> str:
    varied = ", ".join(f"{k} = {v!r}" for k, v in plan.varied.items()) or "none"
    return (f"# run {plan.id} of the sweep {sweep.name!r} ({sweep.path}), from {plan.base}\n"
            f"# varied: {varied}; seed {plan.seed}; rerun alone: bench run <this file>\n\n" + dumps(plan.doc))


class _Sweep:
    """The state of one sweep execution (what has finished, what is in flight)."""

    def __init__(self, sweep: Sweep, plans: list[RunPlan], out: Path, options: SweepOptions, workers: int):
        self.sweep, self.plans, self.out, self.options, self.workers = sweep, plans, out, options, workers
        self.records: dict[str, dict] = {}
        self.attempts: dict[str, int] = {}
        self.started = datetime.datetime.now().isoformat(timespec="seconds")
        self.engine_text = ""
        self.wall0 = time.perf_counter()
        self.run_wall_s = 0.0

    def header(self, status: str) -> dict:
        return {"sweep": self.sweep.name, "file": str(self.sweep.path), "status": status, "started": self.started,
                "planned": len(self.plans), "engine": self.engine_text, "workers": self.workers,
                "wall_time_s": round(time.perf_counter() - self.wall0, 3),
                "runs_wall_time_s": round(self.run_wall_s, 3)}

    def requirements(self) -> list[dict]:
        requirements = self.sweep.requirements or (Requirement("every run passes", pass_rate_min=1.0, confidence=0.5),)
        runs = list(self.records.values())
        results = []
        for q in requirements:
            result = q.evaluate(runs)
            if not self.sweep.requirements:        # a plain suite: every run passes, no statistics
                result.update(passed=result["passed_runs"] == result["n"] and result["n"] > 0, judged_on="all runs",
                              ci=None, confidence=None)
            results.append(result)
        return results

    def save(self, status: str) -> list[dict]:
        requirements = self.requirements()
        write_sweep_json(self.out, self.header(status), list(self.records.values()), requirements)
        write_runs_csv(self.out, list(self.records.values()))
        return requirements

    def finish(self, plan: RunPlan, result: dict) -> dict:
        run_dir = self.out / "runs" / plan.id
        if result.get("files") is not None:                 # shipped back by a remote worker
            for name, data in result["files"].items():
                (run_dir / name).write_bytes(data)
            _point_summary_at(run_dir)
        record = run_record(plan, result, f"runs/{plan.id}", self.attempts.get(plan.id, 1))
        (run_dir / "result.json").write_text(json.dumps(record, indent=1, default=str) + "\n")
        self.records[plan.id] = record
        self.run_wall_s += record["wall_time_s"]
        return record


def _point_summary_at(run_dir: Path) -> None:
    """A shipped summary.json names the worker's temporary scenario file: name the sweep folder's."""
    path = run_dir / "summary.json"
    if path.exists():
        summary = json.loads(path.read_text())
        summary["scenario_file"] = str(run_dir / "scenario.toml")
        path.write_text(json.dumps(summary, indent=2) + "\n")


def run_sweep(sweep: Sweep, options: SweepOptions = SweepOptions()) -> SweepOutcome:
    """Run every run of ``sweep`` not already finished; write sweep.json, runs.csv, junit.xml, report.html."""
    plans = expand(sweep)
    workers = options.workers or default_workers()
    if workers < 1:
        raise BadInput(f"--workers {workers}: expected a number of runs at once >= 1")
    out = _out_dir(sweep, options)
    state = _Sweep(sweep, plans, out, options, workers)
    todo = _prepare(state)
    fmu_path = options.fmu
    if fmu_path is None and todo:
        from ..fmu import ensure_built
        fmu_path = ensure_built()                  # once, before the workers (they would race to build it)
    progress = SweepProgress(len(plans), enabled=options.progress)
    progress.update(state.records.values(), skipped=len(plans) - len(todo))
    status = "complete"
    try:
        with engine(options.cluster, workers) as pool:
            state.engine_text = pool.description
            fmu_bytes = Path(fmu_path).read_bytes() if pool.ships_files and fmu_path else None

            def task(plan: RunPlan) -> Task:
                return Task(plan.id, _scenario_text(sweep, plan),
                            None if pool.ships_files else str(out / "runs" / plan.id),
                            reports=sweep.header.reports, spin_s=options.spin_s,
                            fmu_path=None if fmu_bytes is not None else (str(fmu_path) if fmu_path else None),
                            fmu_bytes=fmu_bytes)
            try:
                status = _execute(state, pool, todo, task, progress)
            except KeyboardInterrupt:
                pool.stop()                        # the running runs end (their controllers with them)
                raise
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        progress.close()
    requirements = state.save(status)
    runs = list(state.records.values())
    if status == "complete":
        write_junit(out, sweep.name, runs, requirements)
        from .html import write_html
        write_html(out, state.header(status), runs, requirements, sweep)
    _print(state, requirements, status)
    if status != "complete":
        return SweepOutcome(EXIT_ABORTED, out, load_sweep_json(out) or {})
    return SweepOutcome(EXIT_PASS if all(q["passed"] for q in requirements) else EXIT_FAIL, out,
                        load_sweep_json(out) or {})


def _prepare(state: _Sweep) -> list[RunPlan]:
    """Write each run's resolved scenario; keep the finished runs (--resume); the rest is to do."""
    todo = []
    for plan in state.plans:
        run_dir = state.out / "runs" / plan.id
        record = _finished(plan, run_dir) if state.options.resume else None
        if record is not None:
            state.records[plan.id] = record
            continue
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True)
        (run_dir / "scenario.toml").write_text(_scenario_text(state.sweep, plan))
        todo.append(plan)
    state.save("running")
    return todo


def _execute(state: _Sweep, pool, todo: list[RunPlan], task, progress: SweepProgress) -> str:
    """Submit every run, keep ``workers`` busy, retry once a run whose worker was lost."""
    by_future = {}
    queue = list(reversed(todo))
    in_flight = 2 * state.workers                # a little ahead, so that no worker waits for the sweep

    def submit() -> None:
        while queue and len(by_future) < in_flight:
            plan = queue.pop()
            state.attempts[plan.id] = state.attempts.get(plan.id, 0) + 1
            by_future[pool.submit(task(plan))] = plan
    submit()
    while by_future:
        done, _ = pool.wait(by_future, timeout=1.0)
        for future in done:
            plan = by_future.pop(future)
            try:
                result = future.result()
            except BaseException as exc:               # the worker, not the run, failed
                if pool.lost_worker(exc) and state.attempts[plan.id] < MAX_ATTEMPTS:
                    queue.append(plan)
                    continue
                result = {"summary": None, "error": f"worker failed: {type(exc).__name__}: {exc}", "wall_time_s": 0.0}
            if result.get("interrupted"):
                raise KeyboardInterrupt("a worker was interrupted")
            state.finish(plan, result)
            state.save("running")
        submit()
        progress.update(state.records.values())
    return "complete"


def loop_share(runs: list[dict], workers: int, wall_s: float) -> float | None:
    """The share of ``workers`` x ``wall_s`` that the runs spent in their co-simulation loops (the rest
    is each run's start-up and teardown, its report, and the sweep's own work); None without a figure."""
    loops = [r.get("loop_wall_s") for r in runs]
    if not loops or any(v is None for v in loops) or workers < 1 or wall_s <= 0:
        return None
    return sum(loops) / (min(workers, len(runs)) * wall_s)


def _print(state: _Sweep, requirements: list[dict], status: str, stream=None) -> None:
    stream = stream or sys.stdout
    runs = list(state.records.values())
    counts = {v: sum(r["verdict"] == v for r in runs) for v in ("pass", "fail", "error")}
    print(f"sweep {state.sweep.name}: {len(runs)}/{len(state.plans)} runs ({counts['pass']} passed, "
          f"{counts['fail']} failed, {counts['error']} errors) on {state.engine_text or 'no engine'}, "
          f"{time.perf_counter() - state.wall0:.1f} s", file=stream)
    share = loop_share(runs, state.workers, time.perf_counter() - state.wall0)
    if share is not None:
        print(f"  {100 * share:.0f} % of the workers' wall time in the runs' loops (the rest: start-up, teardown, "
              "reports, the sweep's own work)", file=stream)
    for q in requirements:
        print(f"  {'PASS' if q['passed'] else 'FAIL'}  {requirement_text(q)}", file=stream)
    for (scenario, name), note in not_judging(runs).items():
        print(f"  note: {scenario}: {name}: {note}", file=stream)
    print(f"{status}: {state.out / 'sweep.json'}"
          + ("" if status != "complete" else f"  report: {state.out / 'report.html'}"),
          file=stream)
