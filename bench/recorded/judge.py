"""Judge a recorded run: the scenario's bounds and the run's metrics from a CAN log alone (``bench judge``).

As ``bench run`` judges its telemetry (:func:`bench.cosim.verdict.evaluate_bounds`), on the columns a log
gives (:data:`bench.recorded.run.LOG_COLUMNS`): a bound whose metric needs another column (the plant's
true state, the object's position, floor contact: what only the bench knows) is *not judgeable from a log*:
reported so, with the column it needs, and left out of the verdict, never passed.  The verdict is pass
when every judgeable bound passes, fail otherwise (and fail when no bound is judgeable: nothing was shown).

summary.json has the run's schema; its ``metrics.rmse`` are on the sensed signals (``metrics.signals``
says so; ``metrics.rmse_sensed`` holds the same numbers, as in a run's summary), stages 1-4 to the end.
"""
from __future__ import annotations

import math
import re
from typing import Any, Mapping

from ..cosim.verdict import context, expected_status
from ..metrics import SUMMARY_METRICS, TARGET_METRICS, evaluate, json_safe
from ..telemetry import MissingColumn
from ..scenario.bounds import BoundResult
from ..scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M, Scenario
from .run import RecordedRun

#: The text of a bound a log cannot judge (the table's verdict column, summary.json's ``judgeable``).
NOT_JUDGEABLE = "not judgeable from a log"
_COLUMN = re.compile(r"no column '([^']+)'")


def _needs(exc: MissingColumn) -> str:
    """The column a :class:`MissingColumn` names (its message, ``... no column 'x' ...``), else the message."""
    match = _COLUMN.search(str(exc))
    return match.group(1) if match else str(exc)


def judge_bounds(run: RecordedRun, scenario: Scenario) -> list[dict[str, Any]]:
    """Every bound of ``scenario`` on the recorded run, as summary.json writes bounds, plus ``judgeable``
    (and ``needs``: the column a bound a log cannot judge asks for)."""
    results = []
    ctx = context(scenario)
    for bound in scenario.bounds:
        try:
            value = evaluate(run.telemetry, bound.metric, ctx, **dict(bound.params))
        except MissingColumn as exc:
            entry = BoundResult(bound, math.nan, False).as_dict()
            needs = _needs(exc)
            doc = f"{NOT_JUDGEABLE}: its metric needs the column {needs}, which only the bench records"
            entry.update(passed=None, judgeable=False, needs=needs,
                         doc=f"{doc}. {entry['doc']}" if entry["doc"] else doc)
            results.append(entry)
            continue
        except (ValueError, ZeroDivisionError, IndexError):
            value = math.nan
        entry = BoundResult(bound, value, bound.check(value)).as_dict()
        entry["judgeable"] = True
        results.append(entry)
    return results


def verdict_of(bounds: list[Mapping[str, Any]]) -> str:
    judged = [b for b in bounds if b.get("judgeable", True)]
    return "pass" if judged and all(b["passed"] for b in judged) else "fail"


def exit_status(summary: Mapping[str, Any]) -> int:
    """As ``bench run``'s: 0 when the verdict is the scenario's ``expect`` (a pass, but for a fault scenario)."""
    return expected_status(summary["verdict"], summary["expect"])


def judged_metrics(run: RecordedRun, scenario: Scenario) -> dict[str, Any]:
    """The ``metrics`` block: RMS errors on the sensed signals (stages 1-4), and every metric of a run's summary
    a log can give (the others listed in ``not_judgeable`` with the column they need)."""
    ctx = context(scenario)
    telemetry = run.telemetry
    rmse = {name: evaluate(telemetry, f"rmse_{name}", ctx, signal="sensed")
            for name in ("depth_m", "pitch_rad", "roll_rad", "yaw_rad")}
    out: dict[str, Any] = {"rmse": rmse, "rmse_sensed": dict(rmse),
                           "signals": {"rmse": "sensed", "rmse_sensed": "sensed"}}
    missing: dict[str, str] = {}
    for name in (*SUMMARY_METRICS, *TARGET_METRICS):
        try:
            out[name] = evaluate(telemetry, name, ctx)
        except MissingColumn as exc:
            missing[name] = _needs(exc)
        except (ValueError, ZeroDivisionError, IndexError):
            out[name] = math.nan
    out["not_judgeable"] = missing
    return json_safe(out)


def summary_of(run: RecordedRun, scenario: Scenario) -> dict[str, Any]:
    """summary.json of a judged log, in the run's schema (verdict, bounds, metrics, stages, events, counters)."""
    bounds = judge_bounds(run, scenario)
    verdict = verdict_of(bounds)
    metrics = judged_metrics(run, scenario)
    pilot = scenario.pilot
    return {
        "scenario": scenario.name,
        "scenario_file": str(scenario.path),
        "source_log": str(run.source),
        "judged": "from a CAN log: bounds and metrics on the sensed signals; the plant's true state is not in a log",
        "verdict": verdict,
        "expect": scenario.info.expect,
        "error": None,
        "bounds": bounds,
        "metrics": metrics,
        "grasp_tries": int(metrics.get("grasp_tries") or 0),      # the try that grasped, 0 without a grasp
        "sim_time_s": round(run.duration_s, 6),
        "seed": None,
        "nodes": run.nodes.as_dict(),
        "stages": [{"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s} for s in run.stages],
        "events": list(run.events),
        "plant": dict(scenario.plant),
        "target": {"x_m": pilot.release_x_m, "y_m": pilot.release_y_m, "radius_m": pilot.release_radius_m},
        "pool": {"x_m": [-POOL_LENGTH_M / 2, POOL_LENGTH_M / 2], "y_m": [-POOL_WIDTH_M / 2, POOL_WIDTH_M / 2]},
        "counters": {"log": run.stats.as_dict()},
    }


def table(summary: Mapping[str, Any]) -> str:
    """The bounds table and the verdict, as ``bench run`` prints them; a bound a log cannot judge says so."""
    rows = [("bound", "value", "limit", "verdict")]
    for b in summary["bounds"]:
        unit = "" if b["unit"] == "1" else f" {b['unit']}"
        value = "n/a" if b["value"] is None else f"{b['value']:.4g}{unit}"
        limit = b["limit"]
        limit = (f"[{limit[0]:g}, {limit[1]:g}]" if isinstance(limit, list)
                 else f"{'<=' if b['comparator'] == 'le' else '>='} {limit:g}")
        verdict = ("PASS" if b["passed"] else "FAIL") if b.get("judgeable", True) \
            else f"{NOT_JUDGEABLE} (needs {b['needs']})"
        rows.append((b["name"], value, limit, verdict))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = []
    for i, r in enumerate(rows):
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
        if i == 0:
            lines.append("  ".join("-" * w for w in widths))
    stats = summary["counters"]["log"]
    lines.append(f"\nlog {summary['source_log']}  scenario {summary['scenario']}  {summary['sim_time_s']:.1f} s  "
                 f"{stats['frames']} frames  lost {stats['lost_frames']}  other traffic {stats['ignored_transfers']}  "
                 f"gaps {len(stats['gaps'])}")
    lines.append("RMS errors on the sensed signals: " + ", ".join(
        f"{k} {v:.4g}" for k, v in summary["metrics"]["rmse"].items() if v is not None))
    skipped = sum(not b.get("judgeable", True) for b in summary["bounds"])
    expect = summary.get("expect", "pass")
    lines.append(f"verdict: {summary['verdict'].upper()}" + (f" (expected {expect})" if expect != "pass" else "")
                 + (f" ({skipped} bound{'s' if skipped > 1 else ''} {NOT_JUDGEABLE})" if skipped else ""))
    return "\n".join(lines)
