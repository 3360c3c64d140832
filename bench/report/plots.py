"""Plots of a run in the style of the paper's Figures 15-22.

Each plot is a function ``plot(telemetry, options) -> Figure`` registered by
file stem in :data:`PLOTS`; :func:`write_plots` renders them all to PNG.
Figures are ``matplotlib.figure.Figure`` drawn by the Agg canvas directly: no
pyplot, no global state, no display.  Time axes are simulated time; the
stages of the procedure (Section 5.1) are shaded and numbered 1-4, grasp and
release are vertical lines.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from bench.canbus.ids import RAW_COMMAND_FULL_SCALE
from bench.params import load as load_parameters
from bench.telemetry.table import Telemetry

STAGE_COLOURS = {1: "#4c72b0", 2: "#dd8452", 3: "#55a868", 4: "#8172b3"}
STAGE_NAMES = {1: "descend", 2: "grasp", 3: "take off", 4: "carry & release"}
THRUSTER_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
EVENT_STYLE = {"grasp": ("#2a9d40", "grasp"), "release": ("#c0392b", "release")}
RESPONSE, REFERENCE, MEASURED = "#1f4e9c", "#222222", "#9bb7e0"
FAULT_COLOUR = "#e74c3c"
#: A stage shorter than this share of the time axis gets no number (they would overlap).
MIN_LABELLED_SHARE = 0.04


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
    ``max_points``: samples per line before decimation; ``faults``: the fault windows,
    shaded on every time axis.
    """

    pool_x_m: tuple[float, float] = (-2.0, 2.0)
    pool_y_m: tuple[float, float] = (-1.0, 1.0)
    target: Zone | None = None
    title: str = ""
    dpi: int = 110
    max_points: int = 6000
    floor_depth_m: float | None = None
    faults: tuple[FaultWindow, ...] = ()


PlotFunction = Callable[[Telemetry, PlotOptions], Figure]
#: file stem -> plot function; write_plots renders each to ``<stem>.png``.
PLOTS: dict[str, PlotFunction] = {}


def plot(stem: str) -> Callable[[PlotFunction], PlotFunction]:
    """Register a plot function under the stem of its PNG file."""

    def register(func: PlotFunction) -> PlotFunction:
        PLOTS[stem] = func
        return func

    return register


def write_plots(telemetry: Telemetry, out_dir: str | Path, options: PlotOptions | None = None) -> list[Path]:
    """Render every plot of :data:`PLOTS` to ``out_dir/<stem>.png``; returns the paths written.

    A recording without samples has nothing to plot: no files.
    """
    options = options or PlotOptions()
    out_dir = Path(out_dir)
    if len(telemetry) == 0:
        return []
    paths = []
    for stem, func in PLOTS.items():
        figure = func(telemetry, options)
        path = out_dir / f"{stem}.png"
        FigureCanvasAgg(figure).print_png(str(path))
        paths.append(path)
    return paths


# ---------------------------------------------------------------- helpers
def _decimate(telemetry: Telemetry, max_points: int) -> slice:
    """A stride keeping at most about ``max_points`` samples per line."""
    return slice(None, None, max(1, len(telemetry) // max_points))


def _figure(options: PlotOptions, rows: int, height_in: float, title: str) -> tuple[Figure, list[Axes]]:
    figure = Figure(figsize=(10.0, height_in), dpi=options.dpi, layout="constrained")
    axes = list(np.atleast_1d(figure.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]))
    full = f"{options.title}: {title}" if options.title else title
    figure.suptitle(full, fontsize=12, fontweight="bold")
    for ax in axes:
        ax.grid(True, color="#dddddd", linewidth=0.6)
        ax.set_axisbelow(True)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    axes[-1].set_xlabel("Time (s)")
    return figure, axes


def _mark_procedure(telemetry: Telemetry, axes: list[Axes], options: PlotOptions | None = None) -> None:
    """Shade and number the stages on every axis, hatch the fault windows, draw grasp, release and
    try lines.  Labels sit at the top of the first axis, inside it; stages too short to hold a
    number get none."""
    stages = telemetry.stages() if "stage" in telemetry else []
    events = telemetry.events()
    t = telemetry.time_s
    duration = float(t[-1] - t[0]) if t.size > 1 else 1.0
    faults = options.faults if options is not None else ()
    for i, ax in enumerate(axes):
        top = ax.get_xaxis_transform()
        for s in stages:
            ax.axvspan(s.start_s, s.end_s, color=STAGE_COLOURS.get(s.stage, "#999999"), alpha=0.10, lw=0)
            if i == 0 and (s.end_s - s.start_s) >= MIN_LABELLED_SHARE * duration:
                ax.text((s.start_s + s.end_s) / 2, 1.0, str(s.stage), transform=top,
                        ha="center", va="bottom", fontsize=10, fontweight="bold", color="white",
                        bbox=dict(boxstyle="circle,pad=0.25", fc=STAGE_COLOURS.get(s.stage, "#999"), ec="none"))
        for f in faults:
            ax.axvspan(f.start_s, min(f.end_s, float(t[-1])), fc="none", ec=FAULT_COLOUR, hatch="///", lw=0.0,
                       alpha=0.5)
            if i == 0:
                ax.text(f.start_s, 0.97, f" {f.label} ", transform=top, ha="left", va="top", fontsize=7,
                        color=FAULT_COLOUR, bbox=dict(fc="white", ec="none", alpha=0.7, pad=0.5))
        for e in events:
            if e.kind == "try":
                ax.axvline(e.time_s, color="#7f7f7f", lw=0.8, ls=":")
                if i == 0:
                    ax.text(e.time_s, 0.97, f" {e.detail.removeprefix('grasp ')} ", transform=top,
                            rotation=90, ha="right", va="top", fontsize=7, color="#555555")
            if e.kind not in EVENT_STYLE:
                continue
            colour, label = EVENT_STYLE[e.kind]
            ax.axvline(e.time_s, color=colour, lw=1.2, ls="--")
            if i == 0:
                ax.text(e.time_s, 0.97, f" {label} ", transform=top, rotation=90,
                        ha="right", va="top", fontsize=8, color=colour, fontweight="bold")
    if t.size:
        axes[-1].set_xlim(t[0], t[-1])


def _limits(*series: np.ndarray, floor: float, margin: float = 0.12) -> tuple[float, float]:
    """Axis limits around the finite values of ``series``, at least ``floor`` wide, with a margin."""
    finite = np.concatenate([np.asarray(v, dtype=float)[np.isfinite(v)] for v in series])
    if finite.size == 0:
        return -floor / 2, floor / 2
    low, high = float(finite.min()), float(finite.max())
    centre, width = (low + high) / 2, max(high - low, floor)
    return centre - width * (0.5 + margin), centre + width * (0.5 + margin)


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    """Angles (or angle differences) into [-pi, pi)."""
    return (np.asarray(angle_rad, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def _span(values: np.ndarray, low: float, high: float) -> tuple[float, float]:
    """(min, max) of the finite ``values`` widened to include [low, high] (a diverged run has nan/inf)."""
    finite = np.asarray(values)[np.isfinite(values)]
    if finite.size == 0:
        return low, high
    return min(low, float(finite.min())), max(high, float(finite.max()))


def _break_wraps(angle_rad: np.ndarray) -> np.ndarray:
    """Wrapped angles with a gap (nan) where they jump by more than pi, so no line crosses the plot."""
    out = np.array(angle_rad, dtype=float)
    jumps = np.flatnonzero(np.abs(np.diff(out)) > np.pi) + 1
    return np.insert(out, jumps, np.nan)


def _time_with_breaks(t: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    jumps = np.flatnonzero(np.abs(np.diff(angle_rad)) > np.pi) + 1
    return np.insert(np.asarray(t, dtype=float), jumps, np.nan)


def _legend(ax: Axes) -> None:
    """Legend outside the axes on the right, so it never hides data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)


# ---------------------------------------------------------------- plots
@plot("depth")
def depth_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Depth of the body origin vs its reference (m, down is deeper), like Figures 15, 18, 21."""
    figure, (ax,) = _figure(options, 1, 4.2, "Depth controller")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    floor = options.floor_depth_m
    if floor is None:
        floor = load_parameters().values("plant")["floor_depth"]
    ax.axhspan(floor, floor + 0.2, color="#c8b89a", alpha=0.5, lw=0, label="pool floor")
    ax.axhline(floor, color="#8a7550", lw=1.0)
    if "sensor_depth_m" in telemetry:
        ax.plot(t, telemetry.sensor_depth_m[k], color=MEASURED, lw=0.8, label="depth sensor")
    ax.plot(t, telemetry.ref_depth_m[k], color=REFERENCE, lw=1.2, ls="--", label="reference")
    ax.plot(t, telemetry.depth_m[k], color=RESPONSE, lw=1.4, label="depth")
    low = _span(telemetry.depth_m, 0.0, 0.0)[0]
    ax.set_ylim(floor + 0.1, low - 0.1)  # inverted: down is deeper
    ax.set_ylabel("Depth (m)")
    _mark_procedure(telemetry, [ax], options)
    _legend(ax)
    return figure


@plot("attitude")
def attitude_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Pitch, roll and yaw vs their references (rad), like Figures 16, 19, 22."""
    figure, axes = _figure(options, 3, 7.5, "Attitude controller")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    for ax, (name, symbol) in zip(axes, (("pitch", "\\theta"), ("roll", "\\phi"), ("yaw", "\\psi"))):
        ref, angle = telemetry[f"ref_{name}_rad"][k], telemetry[f"{name}_rad"][k]
        if name == "yaw":
            ax.plot(_time_with_breaks(t, ref), _break_wraps(ref), color=REFERENCE, lw=1.2, ls="--",
                    label="reference")
            ax.plot(_time_with_breaks(t, angle), _break_wraps(angle), color=RESPONSE, lw=1.2, label=name)
            low, high = _limits(ref, angle, floor=0.2)
            ax.set_ylim(max(low, -np.pi * 1.05), min(high, np.pi * 1.05))   # autoscaled: a 0.6 rad step shows
        else:
            ax.plot(t, ref, color=REFERENCE, lw=1.2, ls="--", label="reference")
            ax.plot(t, angle, color=RESPONSE, lw=1.2, label=name)
        ax.set_ylabel(f"{name.capitalize()} ${symbol}$ (rad)")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("thrusters")
def thrusters_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """esc.RawCommand values, rotor speeds (rpm) and thrusts (N) of thrusters 1-4; saturation shaded."""
    figure, axes = _figure(options, 3, 7.5, "Thrusters")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    panels = (("cmd{}", "RawCommand"), ("rpm{}", "Rotor speed (rpm)"), ("thrust{}_N", "Thrust (N)"))
    for ax, (pattern, label) in zip(axes, panels):
        for i, colour in enumerate(THRUSTER_COLOURS, start=1):
            if pattern.format(i) in telemetry:
                ax.plot(t, telemetry[pattern.format(i)][k], color=colour, lw=0.9, label=f"thruster {i}")
        ax.set_ylabel(label)
        _legend(ax)
    commands = [telemetry[f"cmd{i}"] for i in range(1, 5) if f"cmd{i}" in telemetry]
    low, high = _limits(*commands, floor=200.0) if commands else (-RAW_COMMAND_FULL_SCALE, RAW_COMMAND_FULL_SCALE)
    for limit in (-RAW_COMMAND_FULL_SCALE, RAW_COMMAND_FULL_SCALE):
        if low <= limit <= high:                      # full scale drawn where the commands reach it
            axes[0].axhline(limit, color="#888888", lw=0.8, ls=":")
    axes[0].set_ylim(max(low, -1.15 * RAW_COMMAND_FULL_SCALE), min(high, 1.15 * RAW_COMMAND_FULL_SCALE))
    if "saturation" in telemetry:
        saturated = np.asarray(telemetry.saturation >= 1)
        axes[0].fill_between(telemetry.time_s, 0, 1, where=saturated, transform=axes[0].get_xaxis_transform(),
                             color="#e74c3c", alpha=0.18, lw=0, label="saturated")
        _legend(axes[0])
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("escs")
def escs_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """What the ESCs report in esc.Status: current (A), voltage (V), temperature (K) and error_count."""
    figure, axes = _figure(options, 4, 8.0, "ESC telemetry")
    k = _decimate(telemetry, options.max_points)
    panels = (("current_A", "Current (A)"), ("voltage_V", "Voltage (V)"), ("temperature_K", "Temperature (K)"),
              ("error_count", "error_count"))
    for ax, (what, label) in zip(axes, panels):
        for i, colour in enumerate(THRUSTER_COLOURS, start=1):
            if f"esc{i}_{what}" in telemetry:
                ax.plot(telemetry.time_s[k], telemetry[f"esc{i}_{what}"][k], color=colour, lw=0.9, label=f"ESC {i}")
        ax.set_ylabel(label)
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("errors")
def errors_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Tracking errors, reference minus response: depth (m), pitch, roll and yaw (rad, yaw wrapped)."""
    figure, axes = _figure(options, 4, 8.5, "Tracking errors (reference - response)")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    panels = (("depth", "m", lambda: telemetry.ref_depth_m - telemetry.depth_m),
              ("pitch", "rad", lambda: telemetry.ref_pitch_rad - telemetry.pitch_rad),
              ("roll", "rad", lambda: telemetry.ref_roll_rad - telemetry.roll_rad),
              ("yaw", "rad", lambda: _wrap(telemetry.ref_yaw_rad - telemetry.yaw_rad)))
    for ax, (name, unit, error) in zip(axes, panels):
        e = np.asarray(error())[k]
        ax.axhline(0.0, color="#888888", lw=0.8)
        ax.plot(t, e, color=RESPONSE, lw=0.9, label=f"{name} error")
        ax.set_ylim(*_limits(e, floor=0.02 if unit == "m" else 0.02))
        ax.set_ylabel(f"{name.capitalize()} ({unit})")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("gripper")
def gripper_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """The gripper: pilot's command and finger position (0 open, 1 closed), payload held (kg)."""
    figure, axes = _figure(options, 2, 4.8, "Gripper")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    ax = axes[0]
    if "gripper_cmd" in telemetry:
        ax.step(t, telemetry.gripper_cmd[k], where="post", color=REFERENCE, lw=1.0, ls="--", label="close command")
    if "gripper_pos" in telemetry:
        ax.plot(t, telemetry.gripper_pos[k], color=RESPONSE, lw=1.3, label="position")
    ax.set_ylim(-0.1, 1.15)
    ax.set_ylabel("Closed (1)")
    _legend(ax)
    ax = axes[1]
    if "payload_kg" in telemetry:
        ax.step(t, telemetry.payload_kg[k], where="post", color="#2a9d40", lw=1.3, label="payload held")
        ax.set_ylim(-0.05, max(0.2, float(np.nanmax(telemetry.payload_kg)) * 1.2))
    ax.set_ylabel("Payload (kg)")
    _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("path")
def path_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Top view of the pool (x north, y east, NED seen from above): path per stage, object, the release zone."""
    figure = Figure(figsize=(10.0, 4.4), dpi=options.dpi, layout="constrained")
    ax = figure.subplots()
    figure.suptitle(f"{options.title}: Top view" if options.title else "Top view", fontsize=12, fontweight="bold")
    (x0, x1), (y0, y1) = options.pool_x_m, options.pool_y_m
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#eaf4fb", ec="#2c3e50", lw=2.0, label="pool walls"))
    if options.target is not None:
        z = options.target
        ax.add_patch(Circle((z.x_m, z.y_m), z.radius_m, fc="#f9e79f", ec="#b7950b", ls="--", lw=1.5,
                            alpha=0.8, label="release zone (the pilot's aim)"))
    x, y = telemetry.x_m, telemetry.y_m
    stage = telemetry.stage.astype(int) if "stage" in telemetry else np.zeros(len(x), int)
    for s in sorted(set(stage.tolist())):
        inside = np.where(stage == s, 1.0, np.nan)
        # extend each run by one sample so the coloured pieces join up
        inside[1:] = np.where(np.isnan(inside[1:]) & ~np.isnan(inside[:-1]), 1.0, inside[1:])
        label = f"stage {s}: {STAGE_NAMES[s]}" if s in STAGE_NAMES else "pre-roll"
        ax.plot(x * inside, y * inside, color=STAGE_COLOURS.get(s, "#999999"), lw=1.8, label=label)
    ax.plot(x[0], y[0], marker="^", color="k", ms=8, ls="none", label="start")
    if telemetry.has("object_x_m", "object_y_m"):
        ox, oy = telemetry.object_x_m, telemetry.object_y_m
        ax.plot(ox[0], oy[0], marker="o", mfc="#f39c12", mec="k", ms=9, ls="none", label="object (start)")
        ax.plot(ox[-1], oy[-1], marker="X", mfc="#f39c12", mec="k", ms=10, ls="none", label="object (end)")
    for e in telemetry.events():
        if e.kind in EVENT_STYLE:
            i = int(np.searchsorted(telemetry.time_s, e.time_s))
            colour, label = EVENT_STYLE[e.kind]
            ax.plot(x[i], y[i], marker="D", color=colour, ms=7, ls="none")
            ax.annotate(label, (x[i], y[i]), xytext=(6, 6), textcoords="offset points", color=colour, fontsize=9)
    margin = 0.25
    (xa, xb), (ya, yb) = _span(x, x0, x1), _span(y, y0, y1)
    ax.set_xlim(xa - margin, xb + margin)
    ax.set_ylim(yb + margin, ya - margin)  # y east points down
    ax.set_aspect("equal")
    ax.set_xlabel("x north (m)")
    ax.set_ylabel("y east (m)")
    ax.grid(True, color="#dddddd", linewidth=0.6)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return figure
