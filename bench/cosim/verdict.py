"""After the run: evaluate the scenario's bounds on the recorded telemetry, write summary.json.

Every value here is computed from telemetry.csv as it is on disk, so that
``bench report DIR`` and a reader of the files get the same numbers.
"""
from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..report.metrics import evaluate, summary_metrics
from ..report.telemetry import Telemetry, TelemetryError
from ..scenario.bounds import BoundResult
from ..scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M, Scenario

#: Exit statuses of ``bench run`` (also in the README).
EXIT_PASS, EXIT_FAIL, EXIT_BAD_INPUT, EXIT_ABORTED = 0, 1, 2, 3


class Verdict(str, enum.Enum):
    """The verdict of a run, as summary.json writes it, with the exit status of ``bench run``."""

    PASS = "pass"            # every bound passed
    FAIL = "fail"            # a bound failed
    ERROR = "error"          # the run aborted

    @property
    def exit_status(self) -> int:
        return {Verdict.PASS: EXIT_PASS, Verdict.FAIL: EXIT_FAIL, Verdict.ERROR: EXIT_ABORTED}[self]


@dataclass
class RunRecord:
    """What the master knows when the loop ends (written into summary.json)."""

    scenario: Scenario
    out_dir: Path
    seed: int
    error: str | None = None            # why the run aborted, None if it completed
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    grasp_tries: int = 0
    versions: dict[str, str] = field(default_factory=dict)
    events: list[dict[str, Any]] = field(default_factory=list)
    realtime: dict[str, float] | None = None
    bus: str = ""
    counters: dict[str, Any] = field(default_factory=dict)
    bounds: list[BoundResult] = field(default_factory=list)     # built-in bounds the master judged (--real-esc)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.nan


def _finite(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def context(scenario: Scenario) -> dict[str, float]:
    """Values of the run that metrics may take as defaults: the [plant] overrides and the
    release target of the pilot (``target_x_m``, ``target_y_m``, ``radius_m``)."""
    p = scenario.pilot
    return {**scenario.plant, "target_x_m": p.release_x_m, "target_y_m": p.release_y_m, "radius_m": p.release_radius_m}


def evaluate_bounds(scenario: Scenario, telemetry: Telemetry) -> list[BoundResult]:
    """Every bound of the scenario against the telemetry (a metric that cannot be computed fails)."""
    results = []
    for bound in scenario.bounds:
        try:
            value = evaluate(telemetry, bound.metric, context(scenario), **dict(bound.params))
        except (ValueError, ZeroDivisionError, IndexError):
            value = math.nan
        results.append(BoundResult(bound, value, bound.check(value)))
    return results


def write_summary(record: RunRecord) -> tuple[dict[str, Any], int]:
    """Compute the verdict, write summary.json, return it with the exit status."""
    out = record.out_dir
    telemetry = None
    try:
        telemetry = Telemetry.load(out / "telemetry.csv")
    except TelemetryError as exc:
        record.error = record.error or f"telemetry unreadable: {exc}"
    bounds = evaluate_bounds(record.scenario, telemetry) if telemetry is not None and len(telemetry) else []
    bounds += record.bounds
    if record.error:
        verdict = Verdict.ERROR
    elif all(b.passed for b in bounds):
        verdict = Verdict.PASS
    else:
        verdict = Verdict.FAIL
    status = verdict.exit_status
    metrics = summary_metrics(telemetry, context(record.scenario)) if telemetry is not None and len(telemetry) else {}
    pilot = record.scenario.pilot
    summary = {
        "scenario": record.scenario.name,
        "scenario_file": str(record.scenario.path),
        "verdict": verdict.value,
        "error": record.error,
        "bounds": [b.as_dict() for b in bounds],
        "metrics": metrics,
        "grasp_tries": record.grasp_tries,
        "sim_time_s": round(record.sim_time_s, 6),
        "wall_time_s": round(record.wall_time_s, 3),
        "real_time_factor": _finite(round(record.real_time_factor, 2)),
        "seed": record.seed,
        "bus": record.bus,
        "versions": record.versions,
        "stages": [{"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s} for s in telemetry.stages()]
        if telemetry is not None and len(telemetry) else [],
        "events": record.events,
        "plant": dict(record.scenario.plant),
        "target": {"x_m": pilot.release_x_m, "y_m": pilot.release_y_m, "radius_m": pilot.release_radius_m},
        "pool": {"x_m": [-POOL_LENGTH_M / 2, POOL_LENGTH_M / 2], "y_m": [-POOL_WIDTH_M / 2, POOL_WIDTH_M / 2]},
        "realtime": record.realtime,
        "counters": record.counters,
        "files": {name: name for name in ("telemetry.csv", "bus.log", "controller.log", "report.html", "junit.xml")
                  if (out / name).exists() or name in ("report.html", "junit.xml")},
    }
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, allow_nan=False, default=_json_default) + "\n")
    tmp.replace(out / "summary.json")
    return summary, status


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):
        return _finite(value.item()) if isinstance(value.item(), float) else value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
