"""The plots of a judged log: what the robot's sensors said against the pilot's references.

A log holds no true state, so the report's depth, attitude and tracking-error plots (true vs reference)
become sensed vs reference here: the depth of the body origin from the depth sensor and the sensed
attitude (:func:`bench.report.options.sensed_depth`, as the RMS errors use it) and the AHRS's Euler
angles.  The other plots of :data:`bench.report.plots.PLOTS` are drawn when the log has their columns.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from matplotlib.figure import Figure

from ..metrics import wrap_angle
from ..metrics.signals import sensor_port
from ..report.options import Lines, PlotOptions, sensed_depth
from ..report.plots import PLOTS, REFERENCE, RESPONSE, _figure, _legend, _mark_procedure, save_png
from ..telemetry import MissingColumn, Telemetry


def depth_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    lines = Lines(telemetry, options, {"sensed": sensed_depth(telemetry, options)})
    figure, (ax,) = _figure(options, 1, 4.4, "Depth controller (sensed, from the log)")
    ax.plot(lines.t, lines["sensed"], color=RESPONSE, lw=1.1, label="sensed depth\n(port corrected)")
    ax.plot(lines.t, lines["ref_depth_m"], color=REFERENCE, lw=1.2, ls="--", label="reference")
    ax.invert_yaxis()
    ax.set_ylabel("Depth (m)")
    _mark_procedure(telemetry, [ax], options)
    _legend(ax)
    return figure


def attitude_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    lines = Lines(telemetry, options)
    figure, axes = _figure(options, 3, 7.5, "Attitude controller (AHRS, from the log)")
    for ax, name in zip(axes, ("pitch", "roll", "yaw")):
        ax.plot(lines.t, lines[f"ahrs_{name}_rad"], color=RESPONSE, lw=1.1, label=f"{name} (AHRS)")
        ax.plot(lines.t, lines[f"ref_{name}_rad"], color=REFERENCE, lw=1.2, ls="--", label="reference")
        ax.set_ylabel(f"{name.capitalize()} (rad)")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


def errors_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    errors = {"depth": telemetry.ref_depth_m - sensed_depth(telemetry, options),
              "pitch": telemetry.ref_pitch_rad - telemetry.ahrs_pitch_rad,
              "roll": telemetry.ref_roll_rad - telemetry.ahrs_roll_rad,
              "yaw": wrap_angle(telemetry.ref_yaw_rad - telemetry.ahrs_yaw_rad)}
    lines = Lines(telemetry, options, errors)
    figure, axes = _figure(options, 4, 8.5, "Tracking errors (reference - sensed, from the log)")
    for ax, name in zip(axes, errors):
        ax.axhline(0.0, color="#888888", lw=0.8)
        ax.plot(lines.t, lines[name], color=RESPONSE, lw=0.9, label=f"{name} error")
        ax.set_ylabel(f"{name.capitalize()} error ({'m' if name == 'depth' else 'rad'})")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


#: The plots of a log, in place of the report's of the same stem.
SENSED_PLOTS = {"depth": depth_plot, "attitude": attitude_plot, "errors": errors_plot}


def write_plots(telemetry: Telemetry, out_dir: Path, options: PlotOptions, plant: dict) -> list[Path]:
    """depth.png, attitude.png and errors.png (sensed), and every plot of the report whose columns the log has."""
    options = replace(options, sensor_port_m=sensor_port(plant.get("sensor_x"), plant.get("sensor_y"),
                                                         plant.get("sensor_z")))
    paths = []
    for stem, func in {**SENSED_PLOTS, **{s: f for s, f in PLOTS.items() if s not in SENSED_PLOTS}}.items():
        try:
            figure = func(telemetry, options)
        except MissingColumn:                 # a plot of the bench's own columns (the path, the object)
            continue
        if figure is not None:
            paths.append(save_png(figure, out_dir / f"{stem}.png"))
    return paths
