"""Fly a recorded run's setpoints on the bench over seeds and set the bench's RMS errors and verdicts beside the log's.

The log is judged as ``bench judge`` judges it (:mod:`bench.recorded`: the scenario's bounds on its
sensed signals, ``DIR/log/``: summary.json, telemetry.csv, plots, report.html); the runs' log pilot
(``[pilot] kind = "log"``) replays it: the pilot's setpoints and gripper requests at their recorded
times, the stages the log's, the controller in the loop.  The runs are a sweep (bench.sweep: in parallel,
``DIR/bench/``), one per seed.
Both sides are measured alike: the RMS error per axis of the robot's own sensors (``signal = "sensed"``)
over the window of the scenario's RMS bound of that axis on the log (to 20 s after the log's release,
for the shipped procedures), and over each stage.  The verdicts compared are those of the scenario's RMS
bounds: the log pilot sends the pilot's commands, not what he saw, so where the robot goes in the plane
(and whether the fingers close on the object) differs from the log's; every bound's verdict is kept
(``judged_verdict``, ``run_verdict``) but not compared.

``DIR/compare.json``::

    {"compared_bounds": [...],
     "log":   {"rmse": {axis: m or rad}, "rmse_stages": {stage: {axis: ...}}, "verdict": ..., "judged_verdict": ...,
               "bounds": [...], "window_end_s": {axis: s or null}},
     "bench": {"rmse_median": {...}, "rmse_range": {axis: [lo, hi]}, "rmse_stages_median": {...},
               "pass_rate": ..., "verdict": ..., "run_pass_rate": ...,
               "runs": [{"seed", "verdict", "run_verdict", "rmse", "dir", "failed_bounds"}]},
     "ratio": {axis: bench median / log}, "within_band": {axis: bool}, "band": [0.7, 1.3],
     "verdict_predicted": bool}
"""
from __future__ import annotations

import datetime
import io
import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..cosim.verdict import context
from ..errors import BadInput, RunAborted
from ..metrics import evaluate, first_release_index, json_safe
from ..telemetry import PROCEDURE, Telemetry
from ..scenario.loader import Scenario
from ..scenario.resolve import resolve_scenario
from ..scenario.setfile import load_set_file, load_with
from ..sweep.spec import Header, Sweep

#: The tracked axes, by their signal's name (summary.json's ``metrics.rmse`` keys).
AXES = ("depth_m", "pitch_rad", "roll_rad", "yaw_rad")
#: The bench predicts the log when its median RMS is within this factor of the log's (each axis).
BAND = (0.7, 1.3)
COMPARE_FORMAT = "udrobot-bench compare 1"


@dataclass(frozen=True)
class CompareOptions:
    scenario: str | Path
    set_file: str | Path | None = None
    seeds: int = 3
    nodes: str | Path | None = None
    out_dir: Path | None = None
    workers: int | None = None
    fmu: Path | None = None
    progress: bool = True


@dataclass(frozen=True)
class CompareOutcome:
    out_dir: Path
    doc: dict
    exit_status: int          # 0: every axis within the band and the verdict predicted, 1: not, 3: the runs aborted


# ------------------------------------------------------------------ measuring
def rmse_params(scenario: Scenario, axis: str) -> dict[str, Any]:
    """The parameters of the scenario's RMS bound on ``axis`` (its window), on the sensed signal."""
    for bound in scenario.bounds:
        if bound.metric == f"rmse_{axis}":
            return {**dict(bound.params), "signal": "sensed"}
    return {"signal": "sensed"}


def window_ends(log: Telemetry, scenario: Scenario) -> dict[str, float | None]:
    """Where each axis's RMS window ends on the log (s): ``until_release_plus_s`` after the log's first release
    (None: the log's end).  The bench's runs are measured over the log's window: whether their fingers
    closed on the object depends on where the replayed tilts took them, not on the log."""
    k = first_release_index(log)
    ends = {}
    for axis in AXES:
        after = rmse_params(scenario, axis).get("until_release_plus_s")
        ends[axis] = float(log.time_s[k]) + after if after is not None and k is not None else None
    return ends


def _until(telemetry: Telemetry, end_s: float) -> Telemetry:
    keep = telemetry.time_s <= end_s + 1e-9
    return Telemetry({name: telemetry[name][keep] for name in telemetry.names}, telemetry.source)


def stage_rmse(telemetry: Telemetry, scenario: Scenario,
               ends: Mapping[str, float | None] | None = None) -> dict[str, dict]:
    """``{"overall": {axis: RMS}, "stages": {"1": {axis: RMS}, ...}}`` of the sensed signals: overall over each
    axis's bound window, per stage over that stage's samples in it (nan: no sample); ``ends``: the windows
    end at these times (s) instead of the telemetry's own release (:func:`window_ends` of the log)."""
    ctx = context(scenario)
    overall, stages = {}, {}
    for axis in AXES:
        params, measured = rmse_params(scenario, axis), telemetry
        if ends is not None:
            params.pop("until_release_plus_s", None)
            measured = _until(telemetry, ends[axis]) if ends[axis] is not None else telemetry
        overall[axis] = evaluate(measured, f"rmse_{axis}", ctx, **params)
        for stage in PROCEDURE:
            stages.setdefault(str(stage), {})[axis] = evaluate(measured, f"rmse_{axis}", ctx,
                                                               **{**params, "stages": [stage]})
    return {"overall": overall, "stages": stages}


def rms_verdict(rmse: Mapping[str, float], scenario: Scenario) -> str:
    """pass when every RMS bound of the scenario holds on these RMS errors (the bounds compared)."""
    checks = [bound.check(rmse[bound.metric[len("rmse_"):]]) for bound in scenario.bounds
              if bound.metric in {f"rmse_{a}" for a in AXES}]
    return "pass" if checks and all(checks) else "fail"


def summarise_runs(runs: list[dict]) -> dict[str, Any]:
    """The bench side: median and range of each RMS over the runs that finished, the pass rate over all."""
    measured = [r for r in runs if r.get("rmse")]

    def stat(get, reduce):
        values = np.array([get(r) for r in measured], dtype=float)
        values = values[np.isfinite(values)]
        return reduce(values) if values.size else math.nan

    median = {a: stat(lambda r: r["rmse"]["overall"][a], np.median) for a in AXES}
    spread = {a: [stat(lambda r: r["rmse"]["overall"][a], np.min), stat(lambda r: r["rmse"]["overall"][a], np.max)]
              for a in AXES}
    stages = {str(s): {a: stat(lambda r: r["rmse"]["stages"][str(s)][a], np.median) for a in AXES}
              for s in PROCEDURE}
    passed = sum(r["verdict"] == "pass" for r in runs)
    rate = passed / len(runs) if runs else math.nan
    return {"rmse_median": median, "rmse_range": spread, "rmse_stages_median": stages, "pass_rate": rate,
            "verdict": "pass" if runs and rate >= 0.5 else "fail", "median_run": median_run(measured, median)}


def median_run(runs: list[dict], median: Mapping[str, float]) -> str | None:
    """The id of the run nearest the median RMS errors (each axis relative to its median)."""
    def distance(r):
        terms = [(r["rmse"]["overall"][a] / median[a] - 1.0) ** 2 for a in AXES
                 if median[a] and math.isfinite(median[a]) and math.isfinite(r["rmse"]["overall"][a])]
        return math.fsum(terms)
    return min(runs, key=distance)["id"] if runs else None


def side_by_side(log: Mapping[str, Any], bench: Mapping[str, Any]) -> dict[str, Any]:
    ratio = {a: bench["rmse_median"][a] / log["rmse"][a] if log["rmse"][a] else math.nan for a in AXES}
    within = {a: bool(math.isfinite(r) and BAND[0] <= r <= BAND[1]) for a, r in ratio.items()}
    return {"ratio": ratio, "within_band": within, "band": list(BAND),
            "verdict_predicted": log["verdict"] == bench["verdict"]}


# ------------------------------------------------------------------ the command
def _out_dir(options: CompareOptions, scenario: Scenario) -> Path:
    out = options.out_dir or Path("runs") / f"compare-{scenario.name}-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    if (out / "compare.json").exists() or (out / "bench" / "sweep.json").exists():
        raise BadInput(f"{out}: holds a comparison already (choose another --out)")
    return out


def compare_log(log: str | Path, options: CompareOptions) -> CompareOutcome:
    """Read and judge ``log``, fly it on the bench over ``options.seeds`` seeds, write DIR/compare.json, the report."""
    from ..recorded import NodeMap
    from ..recorded.command import judge_log
    from ..sweep.runner import SweepOptions, run_sweep

    if options.seeds < 1:
        raise BadInput(f"--seeds {options.seeds}: expected a number of seeds >= 1")
    log = Path(log).resolve()
    path = resolve_scenario(options.scenario)
    keys = load_set_file(options.set_file) if options.set_file else {}
    scenario = load_with(path, options.set_file, keys=keys)
    nodes = Path(options.nodes).resolve() if options.nodes else None
    out = _out_dir(options, scenario)
    made = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:                                # the log is read and checked before anything is written into DIR
        judged = judge_log(log, scenario, nodes=NodeMap.load(nodes) if nodes else None, out=out / "log",
                           stream=io.StringIO())
    except BadInput:
        if made:
            shutil.rmtree(out, ignore_errors=True)
        raise
    recorded = Telemetry.load(out / "log" / "telemetry.csv")
    fixed = {**keys, "pilot.kind": "log", "pilot.log": str(log), "pilot.nodes": str(nodes) if nodes else "",
             "scenario.duration_s": min(round(float(recorded.time_s[-1]) + 1.0, 3), 7200.0)}
    seeds = tuple(range(1, options.seeds + 1))
    sweep = Sweep(Path(f"(bench compare {log.name})"), Header(name=f"compare-{scenario.name}", reports=False,
                                                              scenarios=(str(path),)),
                  (path.resolve(),), seeds, fixed, {}, {}, ())
    outcome = run_sweep(sweep, SweepOptions(out_dir=out / "bench", workers=options.workers, fmu=options.fmu,
                                            progress=options.progress))
    if outcome.exit_status == 3:
        raise RunAborted(f"the bench's runs did not finish ({out / 'bench' / 'sweep.json'})")
    doc = assemble(out, scenario, judged.summary, outcome.doc.get("runs", []),
                   {"file": str(log), "scenario": str(path), "set_file": str(options.set_file or "") or None,
                    "set": keys, "seeds": list(seeds)})
    good = all(doc["within_band"].values()) and doc["verdict_predicted"]
    return CompareOutcome(out, doc, 0 if good else 1)


def assemble(out: Path, scenario: Scenario, judged: Mapping[str, Any], records: list[dict],
             about: Mapping[str, Any]) -> dict[str, Any]:
    """compare.json (written, with the report) from the judged log in ``out/log`` (``judged``: its summary) and
    the sweep's run records in ``out/bench``."""
    recorded = Telemetry.load(out / "log" / "telemetry.csv")
    ends = window_ends(recorded, scenario)
    rmse = stage_rmse(recorded, scenario, ends)
    log_side = {"file": about["file"], "verdict": rms_verdict(rmse["overall"], scenario),
                "judged_verdict": judged["verdict"], "bounds": judged["bounds"], "summary": "log/summary.json",
                "window_end_s": ends, "rmse": rmse["overall"], "rmse_stages": rmse["stages"]}
    runs = []
    for record in records:
        telemetry_path = out / "bench" / record["dir"] / "telemetry.csv"
        measured = stage_rmse(Telemetry.load(telemetry_path), scenario, ends) if telemetry_path.exists() else None
        verdict = rms_verdict(measured["overall"], scenario) if measured and record["verdict"] != "error" else "error"
        runs.append({"id": record["id"], "seed": record["seed"], "verdict": verdict,
                     "run_verdict": record["verdict"], "dir": f"bench/{record['dir']}", "rmse": measured,
                     "failed_bounds": [b["name"] for b in record["bounds"] if not b["passed"]]})
    bench_side = {"scenario": about["scenario"], "set_file": about["set_file"], "set": dict(about["set"]),
                  "seeds": about["seeds"], **summarise_runs(runs),
                  "run_pass_rate": sum(r["run_verdict"] == "pass" for r in runs) / len(runs) if runs else None,
                  "runs": runs}
    doc = json_safe({"format": COMPARE_FORMAT, "compared_bounds": [b.name for b in scenario.bounds
                                                                   if b.metric in {f"rmse_{a}" for a in AXES}],
                     "log": log_side, "bench": bench_side, **side_by_side(log_side, bench_side)})
    (out / "compare.json").write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    from .report import write_report

    write_report(out, doc, recorded, scenario)
    return doc


def table(doc: Mapping[str, Any]) -> str:
    """The comparison as ``bench compare`` prints it: each axis's RMS (log, bench median and range, ratio)."""
    lines = [f"{'axis':10s} {'log':>9s} {'bench':>9s} {'bench range':>21s} {'ratio':>6s}"]
    bench = doc["bench"]
    for axis in AXES:
        low, high = (v if v is not None else math.nan for v in bench["rmse_range"][axis])
        ratio = doc["ratio"][axis] if doc["ratio"][axis] is not None else math.nan
        within = "within" if doc["within_band"][axis] else "OUTSIDE"
        lines.append(f"{axis:10s} {_num(doc['log']['rmse'][axis]):>9s} {_num(bench['rmse_median'][axis]):>9s} "
                     f"{f'[{low:.4g}, {high:.4g}]':>21s} {ratio:6.3f}  {within} x[{BAND[0]:g}, {BAND[1]:g}]")
    predicted = "predicted" if doc["verdict_predicted"] else "NOT predicted"
    lines.append(f"log verdict {doc['log']['verdict']}; bench pass rate {_num(bench['pass_rate'])} over "
                 f"{len(bench['runs'])} seeds (verdict {bench['verdict']}): the verdict {predicted}")
    return "\n".join(lines)


def _num(value: float | None) -> str:
    return "nan" if value is None else f"{value:.4g}"
