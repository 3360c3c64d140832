"""``bench calibrate``: ball, bottle and plant over N seeds, compared with the paper.

The runs are a sweep (:mod:`bench.sweep`: a local process pool or Dask), so they go in
parallel and every run folder is kept.  Then, for the 12 cells of Section 6 (object x
axis), the paper's value, the simulated median and 10-90 % range over the seeds and the
ratio; and the behaviours the paper describes (:mod:`.behaviours`), paper vs simulated.
"""
from __future__ import annotations

import datetime
import json
import math
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..report.telemetry import Telemetry, TelemetryError
from ..scenario.resolve import resolve_scenario
from ..sweep.runner import SweepOptions, run_sweep
from ..sweep.spec import Header, Sweep
from ..sweep.stats import Requirement
from . import paper
from .behaviours import BEHAVIOURS

DEFAULT_SEEDS = 10


@dataclass(frozen=True)
class CalibrationOptions:
    seeds: int = DEFAULT_SEEDS
    profile: str = "pool"
    sweep: SweepOptions = SweepOptions()
    objects: tuple[str, ...] = paper.OBJECTS
    fixed: Mapping[str, object] | None = None     # scenario keys set in every run (bench calibrate --set)


def calibration_sweep(options: CalibrationOptions) -> Sweep:
    """The sweep of the calibration: each object's shipped scenario at seeds 1..N, in ``options.profile``."""
    header = Header(name="calibration", description=f"ball, bottle, plant at seeds 1-{options.seeds} "
                    f"({options.profile} profile)", reports=False, scenarios=options.objects)
    requirements = tuple(Requirement(f"the {o} procedure passes", scenario=o, pass_rate_min=0.5, confidence=0.9)
                         for o in options.objects)
    return Sweep(Path("(bench calibrate)"), header, tuple(resolve_scenario(o) for o in options.objects),
                 tuple(range(1, options.seeds + 1)),
                 {"scenario.profile": options.profile, **(options.fixed or {})}, {}, {}, requirements)


def _cell_value(run: Mapping, axis: str) -> float:
    metric = paper.METRIC[axis]
    for b in run.get("bounds") or ():
        if b["metric"] == metric and b["value"] is not None:
            return float(b["value"])
    return math.nan


def collect(sweep_dir: Path) -> dict:
    """Per object: the 4 RMS cells and each behaviour, one value per run, from a finished sweep folder."""
    doc = json.loads((sweep_dir / "sweep.json").read_text())
    values: dict[str, dict[str, list[float]]] = {}
    passed: dict[str, list[bool]] = {}
    for run in doc["runs"]:
        obj = run["scenario"]
        cells = values.setdefault(obj, {})
        for axis in paper.AXES:
            cells.setdefault(axis, []).append(_cell_value(run, axis))
        passed.setdefault(obj, []).append(run["verdict"] == "pass")
        run_dir = sweep_dir / run["dir"]
        try:
            telemetry = Telemetry.load(run_dir / "telemetry.csv")
            summary = json.loads((run_dir / "summary.json").read_text())
        except (OSError, ValueError, TelemetryError):
            telemetry = summary = None
        for b in BEHAVIOURS:
            value = b.measure(telemetry, summary) if telemetry is not None else math.nan
            cells.setdefault(b.name, []).append(value)
    return {"values": values, "passed": passed}


def _stats(xs: list[float]) -> tuple[float, float, float]:
    a = np.asarray([x for x in xs if math.isfinite(x)], dtype=float)
    if not a.size:
        return math.nan, math.nan, math.nan
    return float(np.median(a)), float(np.percentile(a, 10)), float(np.percentile(a, 90))


def tables(collected: dict) -> dict:
    """The two tables (and the ranking) as plain data, for the text and the Markdown."""
    values, cells, behaviours = collected["values"], [], []
    for obj in paper.OBJECTS:
        for axis in paper.AXES:
            if obj not in values:
                continue
            median, p10, p90 = _stats(values[obj][axis])
            ref = paper.RMS[obj][axis].value
            ratio = median / ref if math.isfinite(median) else math.nan
            cells.append({"object": obj, "axis": axis, "unit": paper.UNITS[axis], "paper": ref, "median": median,
                          "p10": p10, "p90": p90, "ratio": ratio,
                          "in_band": paper.BAND[0] <= ratio <= paper.BAND[1] if math.isfinite(ratio) else False})
    for b in BEHAVIOURS:
        medians = {o: _stats(values[o][b.name])[0] for o in values}
        behaviours.append({"name": b.name, "unit": b.unit, "paper": dict(b.paper), "simulated": medians,
                           "present": bool(b.judge(medians)), "judged": b.how})
    ranking = {}
    for axis in ("depth", "pitch"):
        medians = [next((c["median"] for c in cells if c["object"] == o and c["axis"] == axis), math.nan)
                   for o in paper.OBJECTS]
        ranking[axis] = bool(all(math.isfinite(m) for m in medians) and medians[0] < medians[1] < medians[2])
    passes = {o: (sum(p), len(p)) for o, p in collected["passed"].items()}
    return {"cells": cells, "behaviours": behaviours, "ranking": ranking, "passes": passes}


def _f(x: float, unit: str = "") -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.3g}" + (f" {unit}" if unit else "")


def markdown(t: dict, header: str) -> str:
    lines = [header, "", "| object | axis | paper | simulated median | 10-90 % | ratio | in x[0.7, 1.3] |",
             "|---|---|---|---|---|---|---|"]
    for c in t["cells"]:
        lines.append(f"| {c['object']} | {c['axis']} | {_f(c['paper'], c['unit'])} | {_f(c['median'], c['unit'])} "
                     f"| {_f(c['p10'])} - {_f(c['p90'])} | {_f(c['ratio'])} | {'yes' if c['in_band'] else 'no'} |")
    inside = sum(c["in_band"] for c in t["cells"])
    lines += ["", f"{inside} of {len(t['cells'])} cells inside the band.", "",
              "| behaviour | paper | simulated median (ball / bottle / plant) | present | judged on |",
              "|---|---|---|---|---|"]
    for b in t["behaviours"]:
        sim = " / ".join(_f(b["simulated"].get(o, math.nan)) for o in paper.OBJECTS)
        said = "; ".join(f"{o}: {v}" for o, v in b["paper"].items())
        lines.append(f"| {b['name']} ({b['unit']}) | {said} | {sim} | {'yes' if b['present'] else 'no'} "
                     f"| {b['judged']} |")
    for axis, ok in t["ranking"].items():
        lines.append(f"| ranking ball < bottle < plant, {axis} RMS | yes (Section 6) | "
                     f"{'yes' if ok else 'no'} | {'yes' if ok else 'no'} | simulated medians |")
    lines += ["", "Procedures passed (all bounds): " + ", ".join(f"{o} {n}/{m}" for o, (n, m) in t["passes"].items())]
    return "\n".join(lines) + "\n"


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def calibrate(options: CalibrationOptions = CalibrationOptions()) -> tuple[int, Path, str]:
    """Run the calibration sweep and write ``calibration.md`` and ``calibration.json`` into its folder."""
    sweep = calibration_sweep(options)
    outcome = run_sweep(sweep, options.sweep)
    t = tables(collect(outcome.out_dir))
    sets = "".join(f" --set {k}={v!r}" for k, v in (options.fixed or {}).items())
    header = (f"Calibration of the `{options.profile}` profile, seeds 1-{options.seeds}, commit {_commit()}, "
              f"{datetime.date.today()}: `bench calibrate --seeds {options.seeds}"
              f"{' --profile ' + options.profile if options.profile != 'pool' else ''}{sets}`")
    text = markdown(t, header)
    (outcome.out_dir / "calibration.md").write_text(text)
    (outcome.out_dir / "calibration.json").write_text(json.dumps(t, indent=1, default=str) + "\n")
    ok = all(c["in_band"] for c in t["cells"]) and all(b["present"] for b in t["behaviours"]) \
        and all(t["ranking"].values())
    return (0 if ok else 1), outcome.out_dir, text
