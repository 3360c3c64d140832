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
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .. import __version__
from ..errors import EXIT_FAIL, EXIT_PASS, BadInput
from ..telemetry.table import Telemetry, TelemetryError
from ..scenario.loader import load
from ..scenario.resolve import resolve_scenario
from ..sweep.runner import SweepOptions, run_sweep
from ..sweep.spec import Header, Sweep
from ..sweep.stats import Requirement
from ..calibration import paper, trust
from .behaviours import BEHAVIOURS

DEFAULT_SEEDS = 10


@dataclass(frozen=True)
class CalibrationOptions:
    seeds: int = DEFAULT_SEEDS
    first_seed: int = 1                           # seeds first_seed .. first_seed + seeds - 1
    profile: str = "pool"
    sweep: SweepOptions = SweepOptions()
    objects: tuple[str, ...] = paper.OBJECTS
    fixed: Mapping[str, object] | None = None     # scenario keys set in every run (bench calibrate --set)


def _seed_range(options: CalibrationOptions) -> str:
    return f"{options.first_seed}-{options.first_seed + options.seeds - 1}"


def calibration_sweep(options: CalibrationOptions) -> Sweep:
    """The sweep of the calibration: each object's shipped scenario at N seeds from ``first_seed``, in
    ``options.profile``."""
    header = Header(name="calibration", description=f"ball, bottle, plant at seeds {_seed_range(options)} "
                    f"({options.profile} profile)", reports=False, scenarios=options.objects)
    requirements = tuple(Requirement(f"the {o} procedure passes", scenario=o, pass_rate_min=0.5, confidence=0.9)
                         for o in options.objects)
    return Sweep(Path("(bench calibrate)"), header, tuple(resolve_scenario(o) for o in options.objects),
                 tuple(range(options.first_seed, options.first_seed + options.seeds)),
                 {"scenario.profile": options.profile, **(options.fixed or {})}, {}, {}, requirements)


def _cell_bound(run: Mapping, axis: str) -> tuple[float, float]:
    """The run's recorded bound on the cell's RMS metric: (value, limit), nan where it has none."""
    metric = paper.METRIC[axis]
    for b in run.get("bounds") or ():
        if b["metric"] == metric and b["value"] is not None:
            limit = b.get("limit")
            return float(b["value"]), (float(limit) if limit is not None else math.nan)
    return math.nan, math.nan


def collect(sweep_dir: Path) -> dict:
    """Per object: the 4 RMS cells and each behaviour, one value per run, from a finished sweep folder;
    the cells' bounds (limits) and the runs' seeds alongside."""
    doc = json.loads((sweep_dir / "sweep.json").read_text())
    values: dict[str, dict[str, list[float]]] = {}
    limits: dict[str, dict[str, list[float]]] = {}
    passed: dict[str, list[bool]] = {}
    seeds: dict[str, list[int]] = {}
    for run in doc["runs"]:
        obj = run["scenario"]
        cells, bounds = values.setdefault(obj, {}), limits.setdefault(obj, {})
        for axis in paper.AXES:
            value, limit = _cell_bound(run, axis)
            cells.setdefault(axis, []).append(value)
            bounds.setdefault(axis, []).append(limit)
        passed.setdefault(obj, []).append(run["verdict"] == "pass")
        seeds.setdefault(obj, []).append(int(run["seed"]))
        run_dir = sweep_dir / run["dir"]
        try:
            telemetry = Telemetry.load(run_dir / "telemetry.csv")
            summary = json.loads((run_dir / "summary.json").read_text())
        except (OSError, ValueError, TelemetryError):
            telemetry = summary = None
        for b in BEHAVIOURS:
            value = b.measure(telemetry, summary) if telemetry is not None else math.nan
            cells.setdefault(b.name, []).append(value)
    return {"values": values, "passed": passed, "limits": limits, "seeds": seeds}


def join(folders: Sequence[Path]) -> dict:
    """The runs of several recorded calibrations as one (:func:`collect` of each, object by object).

    An object's runs are pooled over the folders (seeds 1-10 of one and 11-20 of another make 20);
    the same object at the same seed in two folders is refused, as it would count one run twice."""
    joined: dict = {"values": {}, "passed": {}, "limits": {}, "seeds": {}}
    where: dict[tuple[str, int], Path] = {}
    for folder in folders:
        if not (folder / "sweep.json").is_file():
            raise BadInput(f"{folder}: no sweep.json; expected the folder of a bench calibrate (or sweep) run")
        part = collect(folder)
        for obj, seeds in part["seeds"].items():
            for seed in seeds:
                if (obj, seed) in where:
                    raise BadInput(f"{folder}: {obj} seed {seed} is also in {where[obj, seed]}; "
                                   "expected each object's seeds in one folder only")
                where[obj, seed] = folder
            joined["seeds"].setdefault(obj, []).extend(seeds)
            joined["passed"].setdefault(obj, []).extend(part["passed"][obj])
            for key in ("values", "limits"):
                mine = joined[key].setdefault(obj, {})
                for name, xs in part[key][obj].items():
                    mine.setdefault(name, []).extend(xs)
    return joined


def _stats(xs: list[float]) -> tuple[float, float, float]:
    a = np.asarray([x for x in xs if math.isfinite(x)], dtype=float)
    if not a.size:
        return math.nan, math.nan, math.nan
    return float(np.median(a)), float(np.percentile(a, 10)), float(np.percentile(a, 90))


def tables(collected: dict) -> dict:
    """The two tables (and the ranking) as plain data, for the text and the Markdown."""
    values, cells, behaviours = collected["values"], [], []
    limits = collected.get("limits") or {}
    for obj in paper.OBJECTS:
        for axis in paper.AXES:
            if obj not in values:
                continue
            median, p10, p90 = _stats(values[obj][axis])
            ref = paper.RMS[obj][axis].value
            ratio = median / ref if math.isfinite(median) else math.nan
            bound = _stats((limits.get(obj) or {}).get(axis) or [])[0]
            cells.append({"object": obj, "axis": axis, "unit": paper.UNITS[axis], "paper": ref, "median": median,
                          "p10": p10, "p90": p90, "ratio": ratio,
                          "in_band": paper.BAND[0] <= ratio <= paper.BAND[1] if math.isfinite(ratio) else False,
                          # the procedure's bound on this cell and how far above the runs it lies: a bound
                          # many times the simulated median passes a controller that many times worse
                          "bound": bound, "bound_over_median": bound / median if median > 0 else math.nan})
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
    lines = [header, "", "| object | axis | paper | simulated median | 10-90 % | ratio | in x[0.7, 1.3] "
             "| bound | bound / median |", "|---|---|---|---|---|---|---|---|---|"]
    for c in t["cells"]:
        lines.append(f"| {c['object']} | {c['axis']} | {_f(c['paper'], c['unit'])} | {_f(c['median'], c['unit'])} "
                     f"| {_f(c['p10'])} - {_f(c['p90'])} | {_f(c['ratio'])} | {'yes' if c['in_band'] else 'no'} "
                     f"| {_f(c.get('bound', math.nan))} | {_f(c.get('bound_over_median', math.nan))} |")
    inside = sum(c["in_band"] for c in t["cells"])
    lines += ["", f"{inside} of {len(t['cells'])} cells inside the band. A bound / median of k: the procedure's "
              "bound passes a controller whose RMS error on that cell is up to k times the simulated one.", "",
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


def _status(t: dict) -> int:
    """0 when the calibration meets its target (every cell in the band, every behaviour, both rankings)."""
    ok = all(c["in_band"] for c in t["cells"]) and all(b["present"] for b in t["behaviours"]) \
        and all(t["ranking"].values())
    return EXIT_PASS if ok else EXIT_FAIL


def recorded(folders: Sequence[Path]) -> tuple[int, str]:
    """The tables of calibrations already run (``bench calibrate --tables DIR...``), joined and judged by
    this bench's measurements and judges; nothing is run or written."""
    t = tables(join(folders))
    header = (f"Tables of the recorded calibration{'s' if len(folders) > 1 else ''} "
              f"{', '.join(f'`{f}`' for f in folders)}, judged by bench {__version__}")
    return _status(t), markdown(t, header)


def record(folders: Sequence[Path], path: Path | None = None) -> Path:
    """Write the recorded calibrations as the shipped procedures' (:mod:`.trust`; default its ``RECORD``),
    keeping the entries of the record already there for the objects the folders do not hold, while they
    are of the shipped scenarios as they are now."""
    path = path or trust.RECORD
    shipped = {o: load(resolve_scenario(o)) for o in paper.OBJECTS}
    doc = trust.make_record(folders, tables(join(folders)), shipped, trust.load_record(path))
    path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    return path


def calibrate(options: CalibrationOptions = CalibrationOptions()) -> tuple[int, Path, str]:
    """Run the calibration sweep and write ``calibration.md`` and ``calibration.json`` into its folder."""
    sweep = calibration_sweep(options)
    outcome = run_sweep(sweep, options.sweep)
    t = tables(collect(outcome.out_dir))
    sets = "".join(f" --set {k}={v!r}" for k, v in (options.fixed or {}).items())
    first = f" --first-seed {options.first_seed}" if options.first_seed != 1 else ""
    header = (f"Calibration of the `{options.profile}` profile, seeds {_seed_range(options)}, bench {__version__}, "
              f"{datetime.date.today()}: `bench calibrate --seeds {options.seeds}{first}"
              f"{' --profile ' + options.profile if options.profile != 'pool' else ''}{sets}`")
    text = markdown(t, header)
    (outcome.out_dir / "calibration.md").write_text(text)
    (outcome.out_dir / "calibration.json").write_text(json.dumps(t, indent=1, default=str) + "\n")
    return _status(t), outcome.out_dir, text
