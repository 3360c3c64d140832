"""Plots of a run in the style of the paper's Figures 15-22.

Each plot is a function ``plot(telemetry, options) -> Figure | None`` registered by
file stem in :data:`PLOTS` (None: nothing worth a figure, e.g. emulated ESCs whose
status never changes); :func:`write_plots` renders them all to PNG.
Figures are ``matplotlib.figure.Figure`` drawn by the Agg canvas directly: no
pyplot, no global state, no display.  The style is a paper's: white, every axis
labelled with its unit, lines min/max-decimated to the pixels they cover, a fixed
layout (no layout pass).  Time axes are simulated time; the stages of the procedure
(Section 5.1) are shaded on every panel, and a strip above the panels numbers them
and names the events (grasp tries, grasp, release, faults), clear of the data.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import blended_transform_factory
from PIL import Image

from bench.canbus.ids import RAW_COMMAND_FULL_SCALE
from bench.params import load as load_parameters
from bench.report.options import (FaultWindow, Lines, PlotOptions, Zone, bucket_size, fault_windows,
                                  minmax_decimate, sensed_depth)
from bench.telemetry.table import Telemetry

__all__ = ["FaultWindow", "Lines", "PLOTS", "PAPER_PLOTS", "PlotOptions", "Zone", "bucket_size", "fault_windows",
           "minmax_decimate", "plot", "save_png", "sensed_depth", "write_plots"]

STAGE_COLOURS = {1: "#4c72b0", 2: "#dd8452", 3: "#55a868", 4: "#8172b3"}
STAGE_NAMES = {1: "descend", 2: "grasp", 3: "take off", 4: "carry & release"}
THRUSTER_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
EVENT_STYLE = {"grasp": ("#2a9d40", "grasp"), "release": ("#c0392b", "release")}
RESPONSE, REFERENCE, MEASURED = "#1f4e9c", "#222222", "#e39b4c"
FAULT_COLOUR = "#e74c3c"
#: A stage shorter than this share of the time axis gets no number (they would overlap).
MIN_LABELLED_SHARE = 0.04


PlotFunction = Callable[[Telemetry, PlotOptions], "Figure | None"]
#: file stem -> plot function; write_plots renders each to ``<stem>.png``.
PLOTS: dict[str, PlotFunction] = {}
#: The figures of the paper (Figures 15-22 and the pool seen from above): what every run draws.
PAPER_PLOTS = ("depth", "attitude", "path")


def plot(stem: str) -> Callable[[PlotFunction], PlotFunction]:
    """Register a plot function under the stem of its PNG file."""

    def register(func: PlotFunction) -> PlotFunction:
        PLOTS[stem] = func
        return func

    return register


def write_plots(telemetry: Telemetry, out_dir: str | Path, options: PlotOptions | None = None,
                stems: Sequence[str] | None = None) -> list[Path]:
    """Render the plots of :data:`PLOTS` (those of ``stems``, default all) to ``out_dir/<stem>.png``;
    returns the paths written.

    A recording without samples has nothing to plot: no files; nor has a plot that returns None
    (an old file of that name is removed, so the folder shows what this recording holds).
    """
    options = options or PlotOptions()
    out_dir = Path(out_dir)
    if len(telemetry) == 0:
        return []
    paths = []
    for stem, func in PLOTS.items():
        if stems is not None and stem not in stems:
            continue
        path = out_dir / f"{stem}.png"
        figure = func(telemetry, options)
        if figure is None:
            path.unlink(missing_ok=True)
            continue
        save_png(figure, path)
        paths.append(path)
    return paths


#: zlib level of a saved PNG: about the size of Pillow's default (6) in two thirds of its time.  The image
#: stays RGB: a palette of the plot's colours would be a third of the size, but Pillow's fast quantiser
#: merges the pale stage shading into white.
PNG_COMPRESS_LEVEL = 3


def save_png(figure: Figure, path: str | Path) -> Path:
    """Draw ``figure`` with Agg and save it as an RGB PNG (Pillow; no alpha channel: the figure is white)."""
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba()).convert("RGB")
    image.save(path, format="png", compress_level=PNG_COMPRESS_LEVEL)
    return Path(path)


# ---------------------------------------------------------------- layout
#: Margins of every time figure (in): left for the y labels, right for the legends, the title, the time labels.
LEFT_IN, RIGHT_IN, TOP_IN, BOTTOM_IN, STRIP_IN = 0.9, 1.75, 0.36, 0.5, 0.36
def _figure(options: PlotOptions, rows: int, height_in: float, title: str) -> tuple[Figure, list[Axes]]:
    """A white figure of ``rows`` time panels sharing the time axis, with room above them for the event
    strip (:func:`_mark_procedure`); fixed margins, no layout engine."""
    width_in = 10.0
    figure = Figure(figsize=(width_in, height_in), dpi=options.dpi, facecolor="white")
    gap_in = 0.22                                     # between two panels
    panel_in = (height_in - TOP_IN - BOTTOM_IN - STRIP_IN - gap_in * (rows - 1)) / rows
    grid = figure.add_gridspec(rows, 1, hspace=gap_in / panel_in,
                               left=LEFT_IN / width_in, right=1 - RIGHT_IN / width_in,
                               top=1 - (TOP_IN + STRIP_IN) / height_in, bottom=BOTTOM_IN / height_in)
    axes = [figure.add_subplot(grid[0])]
    axes += [figure.add_subplot(grid[i], sharex=axes[0]) for i in range(1, rows)]
    full = f"{options.title}: {title}" if options.title else title
    figure.suptitle(full, fontsize=12, fontweight="bold", y=1 - 0.08 / height_in, va="top")
    for ax in axes:
        ax.grid(True, color="#dddddd", linewidth=0.6)
        ax.set_axisbelow(True)
        ax.yaxis.set_major_locator(MaxNLocator(5))
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        if ax is not axes[-1]:
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("Time (s)")
    return figure, axes


def _mark_procedure(telemetry: Telemetry, axes: list[Axes], options: PlotOptions | None = None) -> None:
    """Shade the stages and hatch the fault windows on every axis, draw grasp, release and try
    lines; the event strip above them numbers the stages and names the events, never on the
    data.  Stages too short to hold a number get none; labels that would overlap are staggered."""
    stages = telemetry.stages() if "stage" in telemetry else []
    events = [e for e in telemetry.events() if e.kind == "try" or e.kind in EVENT_STYLE]
    t = telemetry.time_s
    duration = float(t[-1] - t[0]) if t.size > 1 else 1.0
    faults = options.faults if options is not None else ()
    shading = [((s.start_s, 0.0), (s.end_s, 0.0), (s.end_s, 1.0), (s.start_s, 1.0)) for s in stages]
    stage_colours = [STAGE_COLOURS.get(s.stage, "#999999") for s in stages]
    event_colours = [EVENT_STYLE[e.kind][0] if e.kind in EVENT_STYLE else "#7f7f7f" for e in events]
    for ax in axes:
        for f in faults:
            ax.axvspan(f.start_s, min(f.end_s, float(t[-1])), fc="none", ec=FAULT_COLOUR, hatch="///", lw=0.0,
                       alpha=0.5)
        top = ax.get_xaxis_transform()                # x in s, y from the bottom (0) to the top (1) of the axes
        ax.add_collection(PolyCollection(shading, facecolors=stage_colours, alpha=0.10, lw=0, transform=top,
                                         zorder=0.5), autolim=False)   # one artist per axis: cheap to build
        ax.vlines([e.time_s for e in events], 0.0, 1.0, transform=top, colors=event_colours,
                  linewidths=[0.8 if e.kind == "try" else 1.2 for e in events],
                  linestyles=[":" if e.kind == "try" else "--" for e in events])
    if t.size:
        axes[-1].set_xlim(t[0], t[-1])
    figure = axes[0].figure                           # the strip: x in s (the panels'), y in the figure
    strip = blended_transform_factory(axes[0].transData, figure.transFigure)
    bottom, height = axes[0].get_position().y1, STRIP_IN / figure.get_figheight()

    def text(time_s: float, share: float, label: str, **style) -> None:
        figure.text(time_s, bottom + share * height, label, transform=strip, **style)

    for s in stages:
        if (s.end_s - s.start_s) >= MIN_LABELLED_SHARE * duration:
            text((s.start_s + s.end_s) / 2, 0.22, str(s.stage), ha="center", va="center", fontsize=9,
                 fontweight="bold", color="white",
                 bbox=dict(boxstyle="circle,pad=0.2", fc=STAGE_COLOURS.get(s.stage, "#999"), ec="none"))
    marks = [(f.start_s, f.label, FAULT_COLOUR) for f in faults]
    marks += [(e.time_s, EVENT_STYLE[e.kind][1] if e.kind in EVENT_STYLE else e.detail.removeprefix("grasp "),
               EVENT_STYLE[e.kind][0] if e.kind in EVENT_STYLE else "#555555") for e in events]
    last_end = {0: -np.inf, 1: -np.inf}
    for time_s, label, colour in sorted(marks):
        row = 0 if time_s > last_end[0] else 1           # the upper row, or the lower one when it is taken
        text(time_s, 0.95 - 0.42 * row, f" {label}", ha="left", va="top", fontsize=8, color=colour,
             fontweight="bold" if colour != "#555555" else "normal")
        last_end[row] = time_s + 0.011 * duration * (len(label) + 2)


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
    """Legend outside the axes on the right, so it never hides data (none for a panel without labelled lines)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)


# ---------------------------------------------------------------- plots
@plot("depth")
def depth_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Depth of the body origin vs its reference (m, down is deeper), like Figures 15, 18, 21."""
    sensed = sensed_depth(telemetry, options)
    lines = Lines(telemetry, options, {} if sensed is None else {"sensed": sensed})
    figure, (ax,) = _figure(options, 1, 4.4, "Depth controller")
    floor = options.floor_depth_m
    if floor is None:
        floor = load_parameters().values("plant")["floor_depth"]
    ax.axhspan(floor, floor + 0.2, color="#c8b89a", alpha=0.5, lw=0, label="pool floor")
    ax.axhline(floor, color="#8a7550", lw=1.0)
    if sensed is not None:
        ax.plot(lines.t, lines["sensed"], color=MEASURED, lw=0.8, label="sensed depth\n(port corrected)")
    ax.plot(lines.t, lines["ref_depth_m"], color=REFERENCE, lw=1.2, ls="--", label="reference")
    ax.plot(lines.t, lines["depth_m"], color=RESPONSE, lw=1.4, label="true depth")
    low = _span(telemetry.depth_m, 0.0, 0.0)[0]
    ax.set_ylim(floor + 0.1, low - 0.1)  # inverted: down is deeper
    ax.set_ylabel("Depth (m)")
    _mark_procedure(telemetry, [ax], options)
    _legend(ax)
    return figure


@plot("attitude")
def attitude_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Pitch, roll and yaw vs their references (rad), like Figures 16, 19, 22."""
    figure, axes = _figure(options, 3, 6.9, "Attitude controller")
    lines = Lines(telemetry, options)
    t = lines.t
    for ax, (name, symbol) in zip(axes, (("pitch", "\u03b8"), ("roll", "\u03c6"), ("yaw", "\u03c8"))):
        ref, angle = lines[f"ref_{name}_rad"], lines[f"{name}_rad"]
        if name == "yaw":
            ax.plot(_time_with_breaks(t, ref), _break_wraps(ref), color=REFERENCE, lw=1.2, ls="--",
                    label="reference")
            ax.plot(_time_with_breaks(t, angle), _break_wraps(angle), color=RESPONSE, lw=1.2, label=name)
            low, high = _limits(ref, angle, floor=0.2)
            ax.set_ylim(max(low, -np.pi * 1.05), min(high, np.pi * 1.05))   # autoscaled: a 0.6 rad step shows
        else:
            ax.plot(t, ref, color=REFERENCE, lw=1.2, ls="--", label="reference")
            ax.plot(t, angle, color=RESPONSE, lw=1.2, label=name)
        ax.set_ylabel(f"{name.capitalize()} {symbol} (rad)")       # plain text: no mathtext to lay out
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("thrusters")
def thrusters_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """esc.RawCommand values, rotor speeds (rpm) and thrusts (N) of thrusters 1-4; saturation shaded."""
    figure, axes = _figure(options, 3, 7.5, "Thrusters")
    lines = Lines(telemetry, options)
    panels = (("cmd{}", f"Command (of \u00b1{RAW_COMMAND_FULL_SCALE})"), ("rpm{}", "Rotor speed (rpm)"),
              ("thrust{}_N", "Thrust (N)"))
    for ax, (pattern, label) in zip(axes, panels):
        for i, colour in enumerate(THRUSTER_COLOURS, start=1):
            if pattern.format(i) in telemetry:
                ax.plot(lines.t, lines[pattern.format(i)], color=colour, lw=0.9, label=f"thruster {i}")
        ax.set_ylabel(label)
        _legend(ax)
    commands = [telemetry[f"cmd{i}"] for i in range(1, 5) if f"cmd{i}" in telemetry]
    low, high = _limits(*commands, floor=200.0) if commands else (-RAW_COMMAND_FULL_SCALE, RAW_COMMAND_FULL_SCALE)
    for limit in (-RAW_COMMAND_FULL_SCALE, RAW_COMMAND_FULL_SCALE):
        if low <= limit <= high:                      # full scale drawn where the commands reach it
            axes[0].axhline(limit, color="#888888", lw=0.8, ls=":")
    axes[0].set_ylim(max(low, -1.15 * RAW_COMMAND_FULL_SCALE), min(high, 1.15 * RAW_COMMAND_FULL_SCALE))
    if "saturation" in telemetry:
        saturated = lines["saturation"] >= 1
        axes[0].fill_between(lines.t, 0, 1, where=saturated, transform=axes[0].get_xaxis_transform(),
                             color="#e74c3c", alpha=0.18, lw=0, label="saturated")
        _legend(axes[0])
    _mark_procedure(telemetry, axes, options)
    return figure


#: The panels of the ESC figure: the esc.Status field of the telemetry column, its axis label.
ESC_PANELS = (("current_A", "Current (A)"), ("voltage_V", "Voltage (V)"), ("temperature_K", "Temperature (K)"),
              ("error_count", "Errors (count)"))


@plot("escs")
def escs_plot(telemetry: Telemetry, options: PlotOptions) -> Figure | None:
    """What the ESCs report in esc.Status: current (A), voltage (V), temperature (K) and error count;
    a field no ESC changes is left out (an emulated ESC's constant temperature), no figure if all are."""
    def varies(column: str) -> bool:
        values = telemetry[column][np.isfinite(telemetry[column])]
        return values.size > 0 and bool(np.ptp(values) > 0)

    panels = [(what, label, [i for i in range(1, 5) if f"esc{i}_{what}" in telemetry])
              for what, label in ESC_PANELS]
    panels = [(what, label, esc) for what, label, esc in panels if any(varies(f"esc{i}_{what}") for i in esc)]
    if not panels:
        return None
    figure, axes = _figure(options, len(panels), 1.3 + 1.75 * len(panels), "ESC telemetry (esc.Status)")
    lines = Lines(telemetry, options)
    for ax, (what, label, escs) in zip(axes, panels):
        for i in escs:
            ax.plot(lines.t, lines[f"esc{i}_{what}"], color=THRUSTER_COLOURS[i - 1], lw=0.9, label=f"ESC {i}")
        ax.set_ylabel(label)
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("errors")
def errors_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Tracking errors, reference minus response: depth (m), pitch, roll and yaw (rad, yaw wrapped)."""
    figure, axes = _figure(options, 4, 8.5, "Tracking errors (reference - response)")
    errors = {"depth": telemetry.ref_depth_m - telemetry.depth_m,
              "pitch": telemetry.ref_pitch_rad - telemetry.pitch_rad,
              "roll": telemetry.ref_roll_rad - telemetry.roll_rad,
              "yaw": _wrap(telemetry.ref_yaw_rad - telemetry.yaw_rad)}
    lines = Lines(telemetry, options, errors)
    for ax, name in zip(axes, errors):
        unit = "m" if name == "depth" else "rad"
        e = lines[name]
        ax.axhline(0.0, color="#888888", lw=0.8)
        ax.plot(lines.t, e, color=RESPONSE, lw=0.9, label=f"{name} error")
        ax.set_ylim(*_limits(e, floor=0.02))
        ax.set_ylabel(f"{name.capitalize()} error ({unit})")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("gripper")
def gripper_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """The gripper: pilot's command and finger position (0 open, 1 closed), payload held (kg)."""
    figure, axes = _figure(options, 2, 4.8, "Gripper")
    lines = Lines(telemetry, options)
    ax = axes[0]
    if "gripper_cmd" in telemetry:
        ax.step(lines.t, lines["gripper_cmd"], where="post", color=REFERENCE, lw=1.0, ls="--", label="close command")
    if "gripper_pos" in telemetry:
        ax.plot(lines.t, lines["gripper_pos"], color=RESPONSE, lw=1.3, label="finger position")
    ax.set_ylim(-0.1, 1.15)
    ax.set_yticks([0.0, 0.5, 1.0])
    ax.set_ylabel("Closure (0 open, 1 closed)")
    _legend(ax)
    ax = axes[1]
    if "payload_kg" in telemetry:
        ax.step(lines.t, lines["payload_kg"], where="post", color="#2a9d40", lw=1.3, label="payload held")
        ax.set_ylim(-0.05, max(0.2, float(np.nanmax(telemetry.payload_kg)) * 1.2))
    ax.set_ylabel("Payload (kg)")
    _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


@plot("path")
def path_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    """Top view of the pool (x north, y east, NED seen from above): path per stage, object, the release zone."""
    figure = Figure(figsize=(10.0, 4.4), dpi=options.dpi, facecolor="white")
    ax = figure.add_axes((LEFT_IN / 10.0, BOTTOM_IN / 4.4 + 0.02, 1 - (LEFT_IN + 2.4) / 10.0,
                          1 - (TOP_IN + BOTTOM_IN) / 4.4 - 0.02))
    figure.suptitle(f"{options.title}: Top view" if options.title else "Top view", fontsize=12, fontweight="bold",
                    y=1 - 0.08 / 4.4, va="top")
    (x0, x1), (y0, y1) = options.pool_x_m, options.pool_y_m
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#eaf4fb", ec="#2c3e50", lw=2.0, label="pool walls"))
    if options.target is not None:
        z = options.target
        ax.add_patch(Circle((z.x_m, z.y_m), z.radius_m, fc="#f9e79f", ec="#b7950b", ls="--", lw=1.5,
                            alpha=0.8, label="release zone (the pilot's aim)"))
    x, y = telemetry.x_m, telemetry.y_m
    stage = telemetry.stage.astype(int) if "stage" in telemetry else np.zeros(len(x), int)
    keep = np.zeros(len(x), bool)                     # every k-th sample, the first of each stage and the last
    keep[::max(1, len(x) // options.max_points)] = True
    keep[np.flatnonzero(np.diff(stage)) + 1] = True
    keep[-1] = True
    x, y, stage = x[keep], y[keep], stage[keep]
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
            ax.plot(telemetry.x_m[i], telemetry.y_m[i], marker="D", color=colour, ms=7, ls="none")
            ax.annotate(label, (telemetry.x_m[i], telemetry.y_m[i]), xytext=(6, 6), textcoords="offset points",
                        color=colour, fontsize=9)
    margin = 0.25
    (xa, xb), (ya, yb) = _span(telemetry.x_m, x0, x1), _span(telemetry.y_m, y0, y1)
    ax.set_xlim(xa - margin, xb + margin)
    ax.set_ylim(yb + margin, ya - margin)  # y east points down
    ax.set_aspect("equal", anchor="W")
    ax.set_xlabel("x north (m)")
    ax.set_ylabel("y east (m)")
    ax.grid(True, color="#dddddd", linewidth=0.6)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return figure
