"""The plots of a judged log: what the robot's sensors said against the pilot's references.

A log holds no true state, so the report's depth, attitude and tracking-error plots (true vs reference)
become sensed vs reference here: the depth of the body origin from the depth sensor and the sensed
attitude (:func:`bench.metrics.sensed_depth_m`, as the RMS errors use it) and the AHRS's Euler
angles.  The other plots of :data:`bench.report.plots.PLOTS` are drawn when the log has their columns.
"""
from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from ..metrics import sensed_depth_m, wrap_angle
from ..metrics.signals import sensor_port
from ..report.options import Lines
from ..report.plots import PLOTS, REFERENCE, RESPONSE, PlotOptions, _figure, _legend, _mark_procedure, save_png
from ..telemetry import MissingColumn, Telemetry


def depth_plot(telemetry: Telemetry, options: PlotOptions, port_b) -> Figure:
    figure, (ax,) = _figure(options, 1, 4.2, "Depth controller (sensed, from the log)")
    lines = Lines(telemetry, options, {"sensed": sensed_depth_m(telemetry, port_b)})
    ax.plot(lines.t, lines["sensed"], color=RESPONSE, lw=1.1, label="sensed depth\n(port corrected)")
    ax.plot(lines.t, lines["ref_depth_m"], color=REFERENCE, lw=1.2, ls="--", label="reference")
    ax.invert_yaxis()
    ax.set_ylabel("Depth (m)")
    _mark_procedure(telemetry, [ax], options)
    _legend(ax)
    return figure


def attitude_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    figure, axes = _figure(options, 3, 7.5, "Attitude controller (AHRS, from the log)")
    lines = Lines(telemetry, options)
    for ax, name in zip(axes, ("pitch", "roll", "yaw")):
        ax.plot(lines.t, lines[f"ahrs_{name}_rad"], color=RESPONSE, lw=1.1, label=f"{name} (AHRS)")
        ax.plot(lines.t, lines[f"ref_{name}_rad"], color=REFERENCE, lw=1.2, ls="--", label="reference")
        ax.set_ylabel(f"{name.capitalize()} (rad)")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


def errors_plot(telemetry: Telemetry, options: PlotOptions, port_b) -> Figure:
    figure, axes = _figure(options, 4, 8.5, "Tracking errors (reference - sensed, from the log)")
    errors = (("depth", "m", telemetry.ref_depth_m - sensed_depth_m(telemetry, port_b)),
              ("pitch", "rad", telemetry.ref_pitch_rad - telemetry.ahrs_pitch_rad),
              ("roll", "rad", telemetry.ref_roll_rad - telemetry.ahrs_roll_rad),
              ("yaw", "rad", wrap_angle(telemetry.ref_yaw_rad - telemetry.ahrs_yaw_rad)))
    lines = Lines(telemetry, options, {name: error for name, _, error in errors})
    for ax, (name, unit, _) in zip(axes, errors):
        ax.axhline(0.0, color="#888888", lw=0.8)
        ax.plot(lines.t, lines[name], color=RESPONSE, lw=0.9, label=f"{name} error")
        ax.set_ylabel(f"{name.capitalize()} ({unit})")
        _legend(ax)
    _mark_procedure(telemetry, axes, options)
    return figure


def write_plots(telemetry: Telemetry, out_dir: Path, options: PlotOptions, plant: dict) -> list[Path]:
    """depth.png, attitude.png and errors.png (sensed), and every plot of the report whose columns the log has."""
    port = sensor_port(plant.get("sensor_x"), plant.get("sensor_y"), plant.get("sensor_z"))
    figures = {"depth": lambda: depth_plot(telemetry, options, port),
               "attitude": lambda: attitude_plot(telemetry, options),
               "errors": lambda: errors_plot(telemetry, options, port)}
    for stem, func in PLOTS.items():
        figures.setdefault(stem, lambda func=func: func(telemetry, options))
    paths = []
    for stem, make in figures.items():
        try:
            figure = make()
        except MissingColumn:                 # a plot of the bench's own columns (the path, the object)
            continue
        if figure is not None:
            paths.append(save_png(figure, out_dir / f"{stem}.png"))
    return paths
