"""The zoomable time-series panels of ``report.html``: the telemetry, decimated, and a small plotter.

The PNGs of :mod:`bench.report.plots` cannot be zoomed; these panels can, with no network: the
data is a JSON document inside the page (``<script type="application/json">``) and the plotter
is ``tsplot.js`` (vanilla JavaScript on a canvas, packaged beside this module) inlined after it.
Drag across a panel to zoom the time axis of every panel, double-click to reset, hover for the
time and the values.  Stages are shaded and numbered, fault windows hatched, grasp and release
drawn as dashed lines and grasp tries as dotted ones, as in the PNGs.

Decimation (:func:`minmax_decimate`) keeps the page small: a recording longer than
``max_points`` samples is cut into ``max_points / 2`` buckets of consecutive samples, and each
bucket keeps, for every column, its minimum and its maximum in the order they occurred, at the
times of the bucket's first and last samples; so a one-sample spike survives, and a value's time
is known to within one bucket.  The values are written as integers in units of a quantum per
column (``QUANTA``: 0.1 mm, 0.1 mrad, 1 rpm, ...), the times in ms.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from typing import Mapping, Sequence

import numpy as np

from bench.canbus.ids import RAW_COMMAND_FULL_SCALE
from bench.telemetry.columns import BY_NAME
from bench.report.options import bucket_size as _bucket_size, fault_windows, minmax_decimate, sensed_depth
from bench.report.plots import (EVENT_STYLE, FAULT_COLOUR, MEASURED, REFERENCE, RESPONSE, STAGE_COLOURS,
                                THRUSTER_COLOURS)
from bench.telemetry.table import Telemetry

#: Samples per column embedded at most (two per bucket); 6,000 keeps a 480 s run near 1 MB of data.
MAX_POINTS = 6000
#: The time quantum of the embedded data (s).
TIME_QUANTUM_S = 1e-3
#: The value quantum of a column by its unit (in that unit); QUANTA_BY_NAME overrides it.
QUANTA = {"m": 1e-4, "rad": 1e-4, "rpm": 1.0, "N": 1e-3, "": 1.0, "1": 1e-3, "kg": 1e-4}
QUANTA_BY_NAME = {"gripper_cmd": 1.0, "payload_attached": 1.0}


#: The one panel column not in telemetry.csv: the sensed depth of the body origin (plots.sensed_depth, m).
SENSED_DEPTH = "sensed_depth_m"


@dataclass(frozen=True)
class Series:
    """One line of a panel: a telemetry column, its label and colour; ``dash`` for a reference,
    ``wrap`` for an angle whose jumps of more than pi are not joined (yaw), ``step`` for a
    value held from one sample to the next (drawn as steps: a RawCommand, a 0/1 flag)."""

    column: str
    label: str
    colour: str
    dash: bool = False
    wrap: bool = False
    step: bool = False


@dataclass(frozen=True)
class Panel:
    """One canvas: a title with the unit, its series, ``invert`` for depth (down is deeper); the value
    axis spans at least ``min_span`` (in the unit) and always shows the values of ``include`` (a flat
    signal is drawn on a sane axis, not one a quantum wide)."""

    title: str
    series: tuple[Series, ...]
    invert: bool = False
    min_span: float = 1e-3
    include: tuple[float, ...] = ()


def _attitude(name: str) -> Panel:
    wrap = name == "yaw"
    return Panel(f"{name.capitalize()} (rad)", (
        Series(f"ref_{name}_rad", "reference", REFERENCE, dash=True, wrap=wrap),
        Series(f"{name}_rad", name, RESPONSE, wrap=wrap)), min_span=0.02)


#: The panels of the page, top to bottom.
PANELS: tuple[Panel, ...] = (
    Panel("Depth (m)", (Series(SENSED_DEPTH, "sensed depth (port corrected)", MEASURED),
                        Series("ref_depth_m", "reference", REFERENCE, dash=True),
                        Series("depth_m", "true depth", RESPONSE)), invert=True, min_span=0.1),
    _attitude("roll"), _attitude("pitch"), _attitude("yaw"),
    Panel(f"esc.RawCommand (of \u00b1{RAW_COMMAND_FULL_SCALE})", tuple(Series(f"cmd{i}", f"thruster {i}", c, step=True)
                                                 for i, c in enumerate(THRUSTER_COLOURS, start=1)), min_span=200.0),
    Panel("Rotor speed (rpm)", tuple(Series(f"rpm{i}", f"thruster {i}", c) for i, c in enumerate(THRUSTER_COLOURS, 1)),
          min_span=100.0),
    Panel("Thrust (N)", tuple(Series(f"thrust{i}_N", f"thruster {i}", c) for i, c in enumerate(THRUSTER_COLOURS, 1)),
          min_span=1.0),
    Panel("Gripper (0 open, 1 closed; payload held 0/1)", (
        Series("gripper_cmd", "close command", REFERENCE, dash=True, step=True),
        Series("gripper_pos", "finger position", RESPONSE),
        Series("payload_attached", "payload held", EVENT_STYLE["grasp"][0], step=True)), include=(0.0, 1.0)),
)


def declared_columns(panels: Sequence[Panel] = PANELS) -> tuple[str, ...]:
    """Every telemetry column the panels show, in order."""
    return tuple(s.column for p in panels for s in p.series)


def quantum(column: str) -> float:
    """The resolution a column is embedded with, in its unit (columns.py)."""
    if column in QUANTA_BY_NAME:
        return QUANTA_BY_NAME[column]
    unit = "m" if column == SENSED_DEPTH else BY_NAME[column].unit if column in BY_NAME else "1"
    return QUANTA.get(unit, 1e-4)


def bucket_size(samples: int, max_points: int = MAX_POINTS) -> int:
    """Samples per bucket of the embedded data (plots.bucket_size)."""
    return _bucket_size(samples, max_points)


def _unit(column: str) -> str:
    return "m" if column == SENSED_DEPTH else BY_NAME[column].unit if column in BY_NAME else ""


def columns(summary: Mapping, telemetry: Telemetry) -> dict[str, np.ndarray]:
    """The recorded columns the panels show, and the sensed depth where its columns were recorded."""
    from bench.report import plot_options

    out = {c: telemetry[c] for c in declared_columns() if c in telemetry}
    sensed = sensed_depth(telemetry, plot_options(summary))
    if sensed is not None:
        out[SENSED_DEPTH] = sensed
    return out


def _quantise(values: np.ndarray, step: float) -> list[int | None]:
    """Values as integers in units of ``step``; None for a non-finite one (numpy does the work: the
    list is made in C, and only a column with non-finite values is patched value by value)."""
    scaled = np.round(np.asarray(values, dtype=float) / step)
    finite = np.isfinite(scaled)
    out = np.where(finite, scaled, 0).astype(np.int64).tolist()
    for k in np.flatnonzero(~finite).tolist():
        out[k] = None
    return out


def payload(summary: Mapping, telemetry: Telemetry, max_points: int = MAX_POINTS) -> dict:
    """The JSON document the plotter reads: times, the panels with their columns' values, the
    stages, fault windows and events.  Columns missing from the recording are left out."""
    available = columns(summary, telemetry)
    panels = [(p, [s for s in p.series if s.column in available]) for p in PANELS]
    panels = [(p, series) for p, series in panels if series]
    shown = {s.column: available[s.column] for _, series in panels for s in series}
    t, decimated = minmax_decimate(telemetry.time_s, shown, max_points)
    end_s = float(telemetry.time_s[-1]) if len(telemetry) else 0.0
    return {
        "time_quantum_s": TIME_QUANTUM_S,
        "t": _quantise(t, TIME_QUANTUM_S),
        "samples": len(telemetry),
        "bucket_samples": bucket_size(len(telemetry), max_points),
        "panels": [{"title": p.title, "invert": p.invert, "min_span": p.min_span, "include": list(p.include),
                    "series": [
            {"column": s.column, "label": s.label, "colour": s.colour, "dash": s.dash, "wrap": s.wrap,
             "step": s.step, "unit": _unit(s.column),
             "quantum": quantum(s.column), "v": _quantise(decimated[s.column], quantum(s.column))}
            for s in series]} for p, series in panels],
        "stages": [{"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s,
                    "colour": STAGE_COLOURS.get(s.stage, "#999999")}
                   for s in (telemetry.stages() if "stage" in telemetry else [])],
        "faults": [{"start_s": f.start_s, "end_s": min(f.end_s, end_s), "label": f.label, "colour": FAULT_COLOUR}
                   for f in fault_windows(summary)],
        "events": [{"time_s": e.time_s, "kind": e.kind,
                    "label": EVENT_STYLE[e.kind][1] if e.kind in EVENT_STYLE else e.detail.removeprefix("grasp "),
                    "colour": EVENT_STYLE[e.kind][0] if e.kind in EVENT_STYLE else "#7f7f7f"}
                   for e in telemetry.events() if e.kind in ("try", *EVENT_STYLE)],
    }


def script() -> str:
    """The plotter (bench/report/tsplot.js)."""
    return (resources.files("bench.report") / "tsplot.js").read_text(encoding="utf-8")


def embed_json(document: object) -> str:
    """JSON that is safe inside a ``<script>`` element: ``<``, ``>`` and ``&`` as \\u escapes."""
    text = json.dumps(document, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def section(summary: Mapping, telemetry: Telemetry, max_points: int = MAX_POINTS) -> str:
    """The HTML of the interactive panels: a container, the data and the plotter ("" without samples)."""
    if len(telemetry) == 0:
        return ""
    document = payload(summary, telemetry, max_points)
    bucket = document["bucket_samples"]
    note = (f"every sample ({document['samples']:,})" if bucket == 1 else
            f"{document['samples']:,} samples in buckets of {bucket}, each keeping its minimum and maximum")
    return (f'<p class="na">Drag across a panel to zoom the time axis of all of them, double-click to reset; '
            f'hover for the values. Data: {note}.</p>\n<div id="tsplot"></div>\n'
            f'<script type="application/json" id="tsplot-data">{embed_json(document)}</script>\n'
            f"<script>\n{script()}</script>")
