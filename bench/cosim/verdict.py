"""After the run: evaluate the scenario's bounds on the recorded telemetry, write summary.json.

Every value here is computed from telemetry.csv as it is on disk, so that
``bench report DIR`` and a reader of the files get the same numbers.
"""
from __future__ import annotations

import dataclasses
import enum
import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..calibration import trust
from ..errors import EXIT_ABORTED, EXIT_FAIL, EXIT_PASS, BadInput
from ..events import EventLog
from ..metrics import evaluate, summary_metrics
from ..telemetry.table import Telemetry, TelemetryError
from ..scenario.bounds import Bound, BoundResult
from ..scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M, Scenario

log = logging.getLogger(__name__)



class Verdict(str, enum.Enum):
    """The verdict of a run, as summary.json writes it, with the exit status of ``bench run``."""

    PASS = "pass"            # every bound passed
    FAIL = "fail"            # a bound failed
    ERROR = "error"          # the run aborted

    @property
    def exit_status(self) -> int:
        return {Verdict.PASS: EXIT_PASS, Verdict.FAIL: EXIT_FAIL, Verdict.ERROR: EXIT_ABORTED}[self]


def expected_status(verdict: str, expect: str) -> int:
    """The exit status of ``bench run`` against ``[scenario].expect``: 0 when the verdict is the
    expected one; otherwise the verdict's status, and 1 for a pass where a fail or error was expected."""
    if verdict == expect:
        return EXIT_PASS
    status = Verdict(verdict).exit_status
    return EXIT_FAIL if status == EXIT_PASS else status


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
    events: EventLog = field(default_factory=EventLog)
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


def cut_short(record: RunRecord, telemetry: Telemetry | None) -> str | None:
    """Why the run ended before its procedure's last stage, when its duration ran out first
    ("the run ended in stage 1 (duration_s = 60 s)"); None for a run that got there or aborted."""
    if record.error or telemetry is None or not len(telemetry) or "stage" not in telemetry:
        return None
    reached, last = int(telemetry.stage.max()), record.scenario.last_stage
    if reached >= last:
        return None
    return f"the run ended in stage {reached} (duration_s = {record.scenario.info.duration_s:g} s)"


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


#: Built into every run that reached the bus: no frame claimed the controller's or the bench's node
#: ids but theirs (bench.cosim.lockstep); a run under a rogue node or beside another bench is no test.
NO_NODE_ID_CONFLICT = Bound(name="no node-id conflict on the bus", metric="node_id_conflicts", unit="1", max=0.0,
                            doc="frames claiming the controller's or the bench's node ids that were not theirs "
                                "(summary counters.node_id_conflicts, by node id)")


def built_in_bounds(record: RunRecord) -> list[BoundResult]:
    """The bounds of every run, whatever its scenario says (those the counters of the run can judge)."""
    conflicts = record.counters.get("node_id_conflicts")
    if conflicts is None:
        return []
    total = float(sum(conflicts.values()))
    return [BoundResult(NO_NODE_ID_CONFLICT, total, NO_NODE_ID_CONFLICT.check(total))]


def write_summary(record: RunRecord, telemetry: Telemetry | None = None) -> tuple[dict[str, Any], int]:
    """Compute the verdict, write summary.json, return it with the exit status; ``telemetry``: the run's
    telemetry.csv already loaded (default: loaded here)."""
    out = record.out_dir
    try:
        telemetry = telemetry if telemetry is not None else Telemetry.load(out / "telemetry.csv")
    except TelemetryError as exc:
        record.error = record.error or f"telemetry unreadable: {exc}"
    bounds = evaluate_bounds(record.scenario, telemetry) if telemetry is not None and len(telemetry) else []
    bounds += built_in_bounds(record) + record.bounds
    if record.error:
        verdict = Verdict.ERROR
    elif all(b.passed for b in bounds):
        verdict = Verdict.PASS
    else:
        verdict = Verdict.FAIL
    status = verdict.exit_status
    metrics = summary_metrics(telemetry, context(record.scenario)) if telemetry is not None and len(telemetry) else {}
    pilot = record.scenario.pilot
    judged = [b.as_dict() for b in bounds]
    short = cut_short(record, telemetry)
    for b in judged if short else ():       # undefined on a run that did not get to the stage
        if b["value"] is None:
            b["note"] = f"not judged: {short}"
    try:
        trust.annotate(record.scenario, judged, trust.load_record())    # what each RMS bound is worth here
    except BadInput as exc:                 # a broken record costs the notes, never the summary
        log.warning("%s", exc)
    summary = {
        "scenario": record.scenario.name,
        "scenario_file": str(record.scenario.path),
        "verdict": verdict.value,
        "expect": record.scenario.info.expect,
        "error": record.error,
        "bounds": judged,
        "metrics": metrics,
        "cut_short": short and f"{short}, before stage {record.scenario.last_stage}, the procedure's last",
        "grasp_tries": record.grasp_tries,
        "sim_time_s": round(record.sim_time_s, 6),
        "wall_time_s": round(record.wall_time_s, 3),
        "real_time_factor": _finite(round(record.real_time_factor, 2)),
        "seed": record.seed,
        "bus": record.bus,
        "versions": record.versions,
        "stages": [{"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s} for s in telemetry.stages()]
        if telemetry is not None and len(telemetry) else [],
        "events": record.events.as_json(),
        "plant": dict(record.scenario.plant),
        "target": {"x_m": pilot.release_x_m, "y_m": pilot.release_y_m, "radius_m": pilot.release_radius_m},
        "pool": {"x_m": [-POOL_LENGTH_M / 2, POOL_LENGTH_M / 2], "y_m": [-POOL_WIDTH_M / 2, POOL_WIDTH_M / 2]},
        "pool_models": pool_models(record.scenario),
        "realtime": record.realtime,
        "counters": record.counters,
        "files": run_files(out),
    }
    _write_json(out / "summary.json", summary)
    return summary, status


def pool_models(scenario: Scenario) -> dict[str, Any]:
    """The pool that acted: the profile and every active ``[pool.*]`` model with its parameters and source
    (what the run's counters.pool then says of it, e.g. the supply's lowest voltage)."""
    return {"profile": scenario.pool.profile,
            "active": {name: dataclasses.asdict(model) for name, model in scenario.pool.active().items()}}


def run_files(out: Path) -> dict[str, str]:
    """Every file of the run folder (name: path relative to it), summary.json included."""
    names = {p.name for p in out.iterdir() if p.is_file() and not p.name.endswith(".tmp")} | {"summary.json"}
    return {name: name for name in sorted(names)}


def save_summary(out: Path, summary: dict[str, Any]) -> None:
    """Write summary.json (atomically; on a full disk over its reserved blocks)."""
    _write_json(out / "summary.json", summary)


#: Bytes summary.json takes from the start of a run (its reserved form, padded with blanks), so
#: that the complete summary can overwrite it in place when the disk fills during the run.
SUMMARY_RESERVED_BYTES = 256 * 1024


def reserve_summary(scenario: Scenario, out: Path, bus: str) -> None:
    """summary.json in a small reserved form, written before anything else of the run: verdict
    ``error`` until :func:`write_summary` completes it at the end."""
    text = json.dumps({"scenario": scenario.name, "scenario_file": str(scenario.path), "verdict": Verdict.ERROR.value,
                       "error": "the run did not finish (summary.json as reserved at its start)",
                       "seed": scenario.info.seed, "bus": bus, "bounds": [], "counters": {}}, indent=2) + "\n"
    (out / "summary.json").write_text(text.ljust(SUMMARY_RESERVED_BYTES))


def _write_json(path: Path, summary: dict[str, Any]) -> None:
    """Atomically (a temporary file renamed); on a full disk, over the reserved file in place."""
    text = json.dumps(summary, indent=2, allow_nan=False, default=_json_default) + "\n"
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(text)
        tmp.replace(path)
        return
    except OSError:
        tmp.unlink(missing_ok=True)
        data = text.encode()
        if not path.exists() or len(data) > path.stat().st_size:
            raise
    with open(path, "r+b") as f:        # the reserved blocks: no new space needed
        f.write(data)
        f.truncate(len(data))


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):
        return _finite(value.item()) if isinstance(value.item(), float) else value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
