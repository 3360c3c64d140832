"""What a run's figures are drawn with, besides its telemetry: the options from its summary.json (the
pool, the release zone, the fault windows, the depth sensor's port) and the lines themselves, min/max
decimated to the pixels they cover, with the sensed depth the bounds judge.  No matplotlib here:
``bench.report.interactive`` and ``bench.report`` use it without drawing.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from bench.telemetry.table import Telemetry


@dataclass(frozen=True)
class Zone:
    """A circular zone on the pool floor (the pilot's release point and its radius): centre (m) and radius (m)."""

    x_m: float
    y_m: float
    radius_m: float


@dataclass(frozen=True)
class FaultWindow:
    """A declared fault, active from ``start_s`` to ``end_s`` (s of simulated time)."""

    start_s: float
    end_s: float
    label: str


def fault_windows(summary: Mapping) -> tuple[FaultWindow, ...]:
    """The faults of a run from its ``fault_start`` / ``fault_end`` events (a fault still
    active when the run ended lasts to its end)."""
    events = [e for e in summary.get("events") or [] if isinstance(e, Mapping)]
    end_of_run = float(summary.get("sim_time_s") or 0.0)
    windows, open_ = [], {}
    for e in events:
        if e.get("kind") == "fault_start":
            open_.setdefault(e.get("detail", ""), []).append(float(e["time_s"]))
        elif e.get("kind") == "fault_end" and open_.get(e.get("detail", "")):
            start = open_[e["detail"]].pop(0)
            windows.append(FaultWindow(start, float(e["time_s"]), str(e["detail"]).split(" from ")[0]))
    for detail, starts in open_.items():
        windows.extend(FaultWindow(start, end_of_run, str(detail).split(" from ")[0]) for start in starts)
    return tuple(sorted(windows, key=lambda w: w.start_s))


@dataclass(frozen=True)
class PlotOptions:
    """What the plots need besides the telemetry.

    ``pool_x_m`` / ``pool_y_m``: the walls (m) in the NED frame of the run (a
    4 m x 2 m pool, Section 5, centred on the origin unless the run says
    otherwise); ``target``: the release zone, if the scenario has one;
    ``max_points``: samples per line (min/max-decimated beyond); ``faults``: the fault windows,
    shaded on every time axis; ``sensor_port_m``: the depth sensor port r_s in {b} (m) that
    turns the port's depth into the sensed depth of the body origin (udrobot.toml, or the run's
    [plant] overrides).
    """

    pool_x_m: tuple[float, float] = (-2.0, 2.0)
    pool_y_m: tuple[float, float] = (-1.0, 1.0)
    target: Zone | None = None
    title: str = ""
    dpi: int = 100
    max_points: int = 1500               # two per pixel column of a panel (735 px at 100 dpi)
    floor_depth_m: float | None = None
    faults: tuple[FaultWindow, ...] = ()
    sensor_port_m: tuple[float, float, float] | None = None


def bucket_size(samples: int, max_points: int) -> int:
    """Samples per bucket: 1 (no decimation) up to ``max_points`` samples, else enough for
    ``max_points / 2`` buckets of two rows each."""
    if max_points < 2:
        raise ValueError(f"max_points must be at least 2, not {max_points}")
    return 1 if samples <= max_points else -(-samples // (max_points // 2))


def minmax_decimate(time_s: np.ndarray, columns: Mapping[str, np.ndarray],
                    max_points: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """At most ``max_points`` samples of each column that keep every bucket's minimum and maximum.

    Returns ``(time_s, columns)``: unchanged when the recording has at most ``max_points``
    samples; else for each bucket of consecutive samples two rows, at the times of its first and
    last samples, holding each column's extreme that came first and then the other.  Non-finite
    samples (a diverged run) are ignored; a bucket with none finite gives nan twice.
    """
    t = np.asarray(time_s, dtype=float)
    n = len(t)
    size = bucket_size(n, max_points)
    if size == 1:
        return t, {name: np.asarray(v, dtype=float) for name, v in columns.items()}
    buckets = -(-n // size)
    pad = buckets * size - n
    first = np.arange(buckets) * size
    last = np.minimum(first + size - 1, n - 1)
    times = np.column_stack([t[first], t[last]]).ravel()
    out = {}
    rows = np.arange(buckets)
    for name, values in columns.items():
        v = np.pad(np.asarray(values, dtype=float), (0, pad), constant_values=np.nan).reshape(buckets, size)
        finite = np.isfinite(v)
        lo = np.argmin(np.where(finite, v, np.inf), axis=1)
        hi = np.argmax(np.where(finite, v, -np.inf), axis=1)
        vmin, vmax = v[rows, lo], v[rows, hi]
        pair = np.where((lo <= hi)[:, None], np.column_stack([vmin, vmax]), np.column_stack([vmax, vmin]))
        pair[~finite.any(axis=1)] = np.nan
        out[name] = pair.ravel()
    return times, out


class Lines:
    """The telemetry min/max-decimated for lines ``max_points`` wide: ``lines.t``, ``lines[name]``."""

    def __init__(self, telemetry: Telemetry, options: PlotOptions, derived: Mapping[str, np.ndarray] | None = None):
        self._telemetry, self._derived, self._max = telemetry, derived or {}, options.max_points
        self.t = minmax_decimate(telemetry.time_s, {}, self._max)[0]
        self._cache: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._cache:
            values = self._derived[name] if name in self._derived else self._telemetry[name]
            self._cache[name] = minmax_decimate(self._telemetry.time_s, {name: values}, self._max)[1][name]
        return self._cache[name]


def sensed_depth(telemetry: Telemetry, options: PlotOptions) -> np.ndarray | None:
    """The depth of the body origin the robot's sensors give (m): the port's depth corrected with the
    sensed attitude, as the bounds with ``signal = "sensed"`` compute it; None without those columns."""
    from bench.metrics.signals import sensed_depth_m, sensor_port

    if not telemetry.has("sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad"):
        return None
    return sensed_depth_m(telemetry, options.sensor_port_m or sensor_port())
