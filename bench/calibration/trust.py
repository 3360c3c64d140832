"""How far a procedure's RMS bound judges a controller: the shipped calibration, read by every run.

A procedure's bound on an RMS cell is 1.3 x the paper's value (:mod:`.paper`).  It judges a
controller only as far as the pool reproduces the paper's error on that cell: where the shipped
controller's median is a fifth of the paper's, the bound passes a controller seven times worse.
A verdict should say so.  ``bench calibrate --tables DIR... --record`` writes the calibration of
the shipped procedures (``shipped.json``, next to this module): per object, the fingerprint of the
procedure as calibrated (:func:`fingerprint`) and the four cells (median and 10-90 % range over
the seeds).  Each run of a procedure whose fingerprint is the recorded one gets, on each of its RMS
bounds that the calibration measured, a ``calibration`` entry (:func:`annotate`) that summary.json,
the console table and the HTML report show.

The fingerprint covers what the calibration's medians depend on besides the controller: the
procedure (its pilot, object, start, sensors, faults, duration and step), its pool (the
``[pool.*]`` levels and ``[plant]`` overrides) and what its bounds measure (metric and window), not
the seed, the bus, the controller command, the limits or the texts (descriptions, sources).
tests/calibration/test_record.py fails when a shipped procedure no longer has the recorded
fingerprint: its calibration is then someone else's, and ``bench calibrate`` must be run again
(docs/calibration.md, "Method").  The physics in the code is not fingerprinted: a change to a
model's equations needs a new calibration as well.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..errors import BadInput, BenchError
from ..scenario.loader import load
from . import paper

RECORD = Path(__file__).with_name("shipped.json")
MIN_SEEDS = 10          # seeds per object a record needs (the calibration's N >= 10)
#: Fields that describe a part rather than set it: they do not enter the fingerprint.
_TEXTS = frozenset({"source", "doc", "description", "about"})
_SECTIONS = ("start", "object", "sensors", "pilot", "profile", "pool", "plant", "faults")
_RUN_ONLY = frozenset({"name", "seed"})          # [scenario] keys a run sets for itself


def _plain(value: Any) -> Any:
    """A scenario's value as JSON-able data, texts left out (dataclasses, mappings, tuples, paths); so is a
    field left empty (``""``: unset, such as ``[pilot].log`` of a pilot that flies no log), which says
    nothing of the procedure."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name not in _TEXTS and getattr(value, f.name) != ""}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items() if k not in _TEXTS}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def fingerprint(scenario) -> str:
    """16 hex digits of SHA-256 over the procedure and its pool (see the module's docstring)."""
    doc = {name: _plain(getattr(scenario, name)) for name in _SECTIONS}
    doc["scenario"] = {k: v for k, v in _plain(scenario.info).items() if k not in _RUN_ONLY}
    doc["measured"] = sorted(json.dumps([b.metric, _plain(b.params)], sort_keys=True)    # the cells' windows
                             for b in scenario.bounds)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def make_record(folders: Sequence[Path], tables: Mapping, shipped: Mapping[str, Any],
                previous: Mapping | None = None) -> dict:
    """The record of recorded calibrations (``tables``: :func:`bench.calibrate.run.tables` of their
    runs): refused unless every run of an object is of ``shipped[object]``, the shipped scenario.  An
    object the folders do not hold keeps its entry of the ``previous`` record while that entry is of the
    shipped scenario as it is now (so one procedure can be calibrated and recorded again alone)."""
    prints: dict[str, set[str]] = {}
    for folder in folders:
        doc = json.loads((folder / "sweep.json").read_text())
        for run in doc["runs"]:
            scenario_file = folder / run["dir"] / "scenario.toml"
            try:
                prints.setdefault(run["scenario"], set()).add(fingerprint(load(scenario_file)))
            except (OSError, BenchError) as exc:
                raise BadInput(f"{scenario_file}: cannot read the run's scenario ({exc})") from exc
    objects = {}
    for obj, found in sorted(prints.items()):
        if obj not in shipped:
            continue
        want = fingerprint(shipped[obj])
        if found != {want}:
            raise BadInput(f"{', '.join(map(str, folders))}: the {obj} runs are not of the shipped "
                           f"{shipped[obj].path} as it is now (fingerprints {', '.join(sorted(found))}, "
                           f"the file's {want}); expected a calibration of the shipped procedures without --set")
        passes = tables["passes"].get(obj, (0, 0))
        if passes[1] < MIN_SEEDS:
            raise BadInput(f"{', '.join(map(str, folders))}: {passes[1]} {obj} runs; expected at least {MIN_SEEDS} "
                           "seeds per object to record (bench calibrate --seeds N)")
        cells = {c["axis"]: {k: c[k] for k in ("paper", "median", "p10", "p90", "ratio", "in_band")}
                 for c in tables["cells"] if c["object"] == obj}
        objects[obj] = {"fingerprint": want, "seeds": passes[1], "passed": passes[0], "cells": cells,
                        "folders": [Path(f).name for f in folders]}
    for obj, entry in ((previous or {}).get("objects") or {}).items():
        if obj in shipped and obj not in objects and entry.get("fingerprint") == fingerprint(shipped[obj]):
            objects[obj] = {**entry, "folders": entry.get("folders", previous.get("folders", []))}
    return {"what": "the shipped procedures' calibration (bench calibrate --tables ... --record); "
                    "read by every run of them (bench/calibration/trust.py)",
            "objects": dict(sorted(objects.items()))}


def load_record(path: Path | None = None) -> Mapping | None:
    """The record at ``path`` (default the shipped one), or None where there is none."""
    path = path or RECORD
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise BadInput(f"{path}: not a calibration record ({exc}); "
                       "expected what bench calibrate --record writes") from exc
    if not isinstance(record, Mapping) or not isinstance(record.get("objects"), Mapping):
        raise BadInput(f"{path}: not a calibration record; expected a JSON object with 'objects'")
    return record


def _axis(metric: str) -> str | None:
    return next((axis for axis, m in paper.METRIC.items() if m == metric), None)


def annotate(scenario, bounds: list[dict], record: Mapping | None) -> None:
    """Add ``calibration`` to each RMS bound (a dict of :meth:`BoundResult.as_dict`) that the record
    measured for this procedure, when the run's procedure and pool are the calibrated ones."""
    entry = (record or {}).get("objects", {}).get(scenario.name)
    if not entry or entry["fingerprint"] != fingerprint(scenario):
        return
    for b in bounds:
        axis = _axis(b.get("metric", ""))
        cell = entry["cells"].get(axis) if axis else None
        limit = b.get("limit")
        if cell is None or not isinstance(limit, (int, float)) or b.get("comparator") != "le":
            continue
        median = cell["median"]
        headroom = limit / median if median and median > 0 else math.nan
        b["calibration"] = {"paper": cell["paper"], "pool_median": median, "pool_p10": cell["p10"],
                            "pool_p90": cell["p90"], "seeds": entry["seeds"], "ratio": cell["ratio"],
                            "judges": bool(cell["in_band"]), "limit_over_median": headroom,
                            "note": note(cell, headroom, entry["seeds"], b.get("unit", ""))}


def caveat(bound: Mapping) -> str | None:
    """The note of a bound (of summary.json or sweep.json) that does not judge a controller here, else None."""
    calibration = bound.get("calibration") or {}
    return None if calibration.get("judges", True) else calibration.get("note")


def note(cell: Mapping, headroom: float, seeds: int, unit: str) -> str:
    """What the bound is worth on this cell, in a sentence for the report."""
    where = (f"the shipped controller's median here is {cell['median']:.3g} {unit} over {seeds} seeds, "
             f"{cell['ratio']:.2f} x the paper's {cell['paper']:g}")
    if cell["in_band"]:
        return f"calibrated: {where}"
    if cell["ratio"] < paper.BAND[0]:
        return (f"not calibrated: {where}: this bound passes a controller up to {headroom:.1f} x worse than the "
                f"shipped one, so its pass says little of this axis in the pool (docs/calibration.md)")
    return (f"not calibrated: {where}: this bound may fail a controller as good as the paper's "
            f"(docs/calibration.md)")
