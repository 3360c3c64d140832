"""The results of a sweep: one record per run, sweep.json, runs.csv and junit.xml.

A run record (an item of ``sweep.json["runs"]``) holds what a reader needs
without opening the run folder: id, scenario, varied values, seed, verdict,
error, bounds, flat metrics, wall time, the folder and the content hash that
``--resume`` matches.  Every file is written to a temporary name and renamed,
so an interrupted sweep leaves the previous complete version.
"""
from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..calibration.trust import caveat
from ..report.junit import describe
from .plan import RunPlan

SWEEP_FORMAT = 1


def flat_metrics(summary: Mapping | None) -> dict[str, float | None]:
    """summary.json's metrics as ``name -> value`` with the names bounds use (``rmse_depth_m``, ...).

    A metric that a bound of the run measured has the bound's value: the bound says how the
    scenario computes it (e.g. ``signal = "sensed"`` over the paper's window); ``rmse_sensed_*``
    are the RMS errors on the sensed signals over every stage."""
    if not summary:
        return {}
    out: dict[str, Any] = {}
    for name, value in (summary.get("metrics") or {}).items():
        if name == "rmse" and isinstance(value, Mapping):
            out.update({f"rmse_{k}": v for k, v in value.items()})
        elif name == "rmse_sensed" and isinstance(value, Mapping):
            out.update({f"rmse_sensed_{k}": v for k, v in value.items()})
        elif isinstance(value, (int, float)) and not isinstance(value, bool) or value is None:
            out[name] = value
    for bound in summary.get("bounds") or ():
        out[bound["metric"]] = bound.get("value")
    return out


def run_record(plan: RunPlan, result: Mapping, run_dir: str, attempts: int) -> dict:
    """The sweep's record of one finished run (from the worker's result)."""
    summary = result.get("summary") or {}
    error = result.get("error")
    return {
        "id": plan.id, "scenario": plan.scenario, "base": str(plan.base), "varied": dict(plan.varied),
        "seed": plan.seed, "hash": plan.hash,
        "verdict": "error" if error or not summary else summary["verdict"], "error": error,
        "bounds": [{"name": b["name"], "metric": b["metric"], "value": b["value"], "limit": b["limit"],
                    "comparator": b["comparator"], "unit": b["unit"], "passed": b["passed"],
                    **({"calibration": {k: b["calibration"][k] for k in ("judges", "note")}}
                       if b.get("calibration") else {})}
                   for b in summary.get("bounds") or ()],
        "metrics": flat_metrics(summary),
        "sim_time_s": summary.get("sim_time_s"), "wall_time_s": round(float(result.get("wall_time_s") or 0.0), 3),
        "loop_wall_s": (summary.get("counters") or {}).get("loop_wall_s"),
        "real_time_factor": summary.get("real_time_factor"), "worker": result.get("worker"), "attempts": attempts,
        "dir": run_dir, "report": f"{run_dir}/report.html",
    }


def not_judging(runs: Sequence[dict]) -> dict[tuple[str, str], str]:
    """(scenario, bound name): the note of each bound that does not judge a controller in its calibrated
    pool (:mod:`bench.calibration.trust`), as the runs recorded it."""
    return {(r["scenario"], b["name"]): caveat(b) for r in sorted(runs, key=lambda r: r["id"])
            for b in r["bounds"] if caveat(b)}


def _write(path: Path, text: str) -> Path:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def _safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_safe(v) for v in value]
    return value


def write_sweep_json(out: Path, header: Mapping, runs: Sequence[dict], requirements: Sequence[dict]) -> Path:
    """sweep.json: the sweep (name, file, status, counts, engine), every finished run, every requirement."""
    counts = {v: sum(r["verdict"] == v for r in runs) for v in ("pass", "fail", "error")}
    doc = {"format": SWEEP_FORMAT, **header, "finished": len(runs), "counts": counts,
           "requirements": list(requirements), "runs": sorted(runs, key=lambda r: r["id"])}
    return _write(out / "sweep.json", json.dumps(_safe(doc), indent=1, allow_nan=False) + "\n")


def load_sweep_json(out: Path) -> dict | None:
    try:
        doc = json.loads((out / "sweep.json").read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("format") == SWEEP_FORMAT else None


def write_runs_csv(out: Path, runs: Sequence[dict]) -> Path:
    """runs.csv: one row per run, a column per varied value and per metric (for pandas / polars)."""
    varied = sorted({k for r in runs for k in r["varied"]})
    metrics = sorted({k for r in runs for k in r["metrics"]})
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["id", "scenario", "seed", "verdict", "failed_bounds", "sim_time_s", "wall_time_s",
                     *varied, *metrics, "dir"])
    for r in sorted(runs, key=lambda r: r["id"]):
        failed = ";".join(b["name"] for b in r["bounds"] if not b["passed"])
        writer.writerow([r["id"], r["scenario"], r["seed"], r["verdict"], failed, r["sim_time_s"], r["wall_time_s"],
                         *(_cell(r["varied"].get(k)) for k in varied), *(_cell(r["metrics"].get(k)) for k in metrics),
                         r["dir"]])
    return _write(out / "runs.csv", buffer.getvalue())


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def _testcase(suite: ET.Element, classname: str, name: str, time_s: float) -> ET.Element:
    return ET.SubElement(suite, "testcase", {"classname": classname, "name": name, "time": f"{time_s:.3f}"})


def write_junit(out: Path, name: str, runs: Sequence[dict], requirements: Sequence[dict]) -> Path:
    """junit.xml: a testsuite per base scenario (a testcase per run), and one of the requirements."""
    root = ET.Element("testsuites", {"name": f"udrobot-sweep {name}"})
    for scenario in sorted({r["scenario"] for r in runs}):
        mine = sorted((r for r in runs if r["scenario"] == scenario), key=lambda r: r["id"])
        suite = ET.SubElement(root, "testsuite", {
            "name": f"{name}.{scenario}", "tests": str(len(mine)),
            "failures": str(sum(r["verdict"] == "fail" for r in mine)),
            "errors": str(sum(r["verdict"] == "error" for r in mine)),
            "time": f"{sum(r['wall_time_s'] or 0 for r in mine):.3f}"})
        for r in mine:
            varied = ", ".join(f"{k}={_cell(v)}" for k, v in r["varied"].items())
            case = _testcase(suite, f"udrobot.sweep.{scenario}", f"{r['id']} seed={r['seed']}"
                             + (f" {varied}" if varied else ""), r["wall_time_s"] or 0.0)
            if r["verdict"] == "error":
                ET.SubElement(case, "error", {"type": "RunError", "message": str(r["error"])}).text = str(r["error"])
            elif r["verdict"] == "fail":
                failed = [b for b in r["bounds"] if not b["passed"]]
                text = "; ".join(f"{b['name']}: {describe(b)}" for b in failed)
                ET.SubElement(case, "failure", {"type": "BoundViolated", "message": text}).text = text
    suite = ET.SubElement(root, "testsuite", {"name": f"{name}.requirements", "tests": str(len(requirements)),
                                              "failures": str(sum(not q["passed"] for q in requirements)),
                                              "errors": "0", "time": "0"})
    for q in requirements:
        case = _testcase(suite, "udrobot.sweep.requirements", q["name"], 0.0)
        if not q["passed"]:
            text = requirement_text(q)
            ET.SubElement(case, "failure", {"type": "RequirementFailed", "message": text}).text = text
    ET.indent(root)
    path = out / "junit.xml"
    tmp = path.with_name("junit.xml.tmp")
    ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)
    tmp.replace(path)
    return path


def requirement_text(q: Mapping) -> str:
    """One line: ``pass rate of X: 46/50 = 92.0 % (95 % CI 81.2-96.8 %), limit >= 90 % on the lower bound``."""
    if q["kind"] == "pass_rate":
        if not q["n"]:
            return f"{q['name']}: no runs"
        if q["ci"] is None:
            return f"{q['name']}: {q['passed_runs']}/{q['n']} passed"
        low, high = q["ci"]
        return (f"{q['name']}: {q['passed_runs']}/{q['n']} = {100 * q['value']:.1f} % "
                f"({100 * q['confidence']:g} % CI {100 * low:.1f}-{100 * high:.1f} %), "
                f"lower bound {'>=' if q['passed'] else '<'} {100 * q['limit']:g} %")
    value = "undefined (a run without the metric)" if q["value"] is None else f"{q['value']:.6g}"
    op = "<=" if q["comparator"] == "le" else ">="
    return f"{q['name']}: {q['statistic']} of {q['metric']} over {q['n']} runs = {value}, limit {op} {q['limit']:g}"
