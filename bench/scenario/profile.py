"""The ``[profile]`` section: time-stamped references for ``[pilot] kind = "profile"``.

    [profile]
    interpolation = "step"            # "step" (default: each reference holds until the next point) or "linear"
    points = [                        # or: csv = "steps.csv" (next to the scenario file), same columns
      { time_s = 0.0,  depth_m = 1.0 },
      { time_s = 60.0, depth_m = 1.5, yaw_rad = 0.6 },
    ]

Columns: ``time_s`` (s, increasing, required), ``depth_m`` (m), ``roll_rad``, ``pitch_rad``,
``yaw_rad`` (rad), ``gripper_close`` (true/false, or 1/0 in a CSV).  A reference missing from a
point keeps its previous value; before the first value: the start depth, level, the start
yaw, gripper open.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .schema import ScenarioError, parse, parse_list, rule

REFERENCES = ("depth_m", "roll_rad", "pitch_rad", "yaw_rad", "gripper_close")


@dataclass(frozen=True)
class ProfilePoint:
    """References from ``time_s`` on; None: keep the previous value."""

    time_s: float = field(metadata=rule(float, "s", minimum=0.0))
    depth_m: float | None = field(default=None, metadata=rule(float, "m", minimum=0.0))
    roll_rad: float | None = field(default=None, metadata=rule(float, "rad", minimum=-0.6, maximum=0.6))
    pitch_rad: float | None = field(default=None, metadata=rule(float, "rad", minimum=-0.6, maximum=0.6))
    yaw_rad: float | None = field(default=None, metadata=rule(float, "rad", minimum=-math.pi, maximum=math.pi))
    gripper_close: bool | None = field(default=None, metadata=rule(bool))


@dataclass(frozen=True)
class Profile:
    interpolation: str = field(default="step", metadata=rule(str, choices=("step", "linear"),
                                                             doc="how references go from one point to the next"))
    csv: str = field(default="", metadata=rule(str, doc="a CSV of points next to the scenario file "
                                                        "(instead of points)"))
    points: tuple[ProfilePoint, ...] = ()


def parse_profile(table: Any, path: Path) -> Profile:
    if not isinstance(table, Mapping):
        raise ScenarioError(path, "[profile]", "a table", table)
    plain = {k: v for k, v in table.items() if k != "points"}
    head = parse(Profile, plain, path, "[profile]")
    if head.csv and "points" in table:
        raise ScenarioError(path, "[profile]", "either points or csv, not both")
    if head.csv:
        points = _read_csv(path.parent / head.csv, path)
    else:
        points = parse_list(ProfilePoint, table.get("points"), path, "[profile].points")
    if not points:
        raise ScenarioError(path, "[profile].points", "at least one point {time_s = ..., depth_m = ...}")
    for i in range(1, len(points)):
        if points[i].time_s <= points[i - 1].time_s:
            raise ScenarioError(path, f"[profile].points[{i}].time_s",
                                f"a time after the previous point's ({points[i - 1].time_s:g} s)", points[i].time_s)
    return Profile(head.interpolation, head.csv, points)


def _read_csv(csv_path: Path, path: Path) -> tuple[ProfilePoint, ...]:
    try:
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as exc:
        raise ScenarioError(path, "[profile].csv", f"a readable CSV file ({csv_path}: {exc.strerror})") from None
    points = []
    for i, row in enumerate(rows):
        where = f"[profile].csv {csv_path.name} row {i + 2}"
        table = {}
        for key, text in row.items():
            if key is None or text is None or text.strip() == "":
                continue
            if key not in ("time_s", *REFERENCES):
                raise ScenarioError(path, f"{where}: column {key!r}", "one of time_s, " + ", ".join(REFERENCES))
            try:
                table[key] = bool(int(text)) if key == "gripper_close" else float(text)
            except ValueError:
                raise ScenarioError(path, f"{where}.{key}", "a number (0 or 1 for gripper_close)", text) from None
        points.append(parse(ProfilePoint, table, path, where))
    return tuple(points)
