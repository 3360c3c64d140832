"""The plots of a judged log: what the robot's sensors said against the pilot's references.

A log holds no true state, so the report's depth, attitude and tracking-error plots (true vs reference)
become sensed vs reference here: the depth of the body origin from the depth sensor and the sensed
attitude (:func:`bench.metrics.sensed_depth_m`, as the RMS errors use it) and the AHRS's Euler
angles.  The other plots of :data:`bench.report.plots.PLOTS` are drawn when the log has their columns.
"""
from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..metrics import sensed_depth_m, wrap_angle
from ..metrics.signals import sensor_port
from ..report.plots import PLOTS, REFERENCE, RESPONSE, PlotOptions, _decimate, _figure, _mark_procedure
from ..telemetry import MissingColumn, Telemetry


def depth_plot(telemetry: Telemetry, options: PlotOptions, port_b) -> Figure:
    figure, (ax,) = _figure(options, 1, 4.2, "Depth controller (sensed, from the log)")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    ax.plot(t, sensed_depth_m(telemetry, port_b)[k], color=RESPONSE, lw=1.1, label="depth (sensor)")
    ax.plot(t, telemetry.ref_depth_m[k], color=REFERENCE, lw=1.2, ls="--", label="reference")
    ax.invert_yaxis()
    ax.set_ylabel("Depth (m)")
    _mark_procedure(telemetry, [ax], options)
    ax.legend(loc="lower right", fontsize=8)
    return figure


def attitude_plot(telemetry: Telemetry, options: PlotOptions) -> Figure:
    figure, axes = _figure(options, 3, 7.5, "Attitude controller (AHRS, from the log)")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    for ax, name in zip(axes, ("pitch", "roll", "yaw")):
        ax.plot(t, telemetry[f"ref_{name}_rad"][k], color=REFERENCE, lw=1.2, ls="--", label="reference")
        ax.plot(t, telemetry[f"ahrs_{name}_rad"][k], color=RESPONSE, lw=1.1, label=f"{name} (AHRS)")
        ax.set_ylabel(f"{name.capitalize()} (rad)")
        ax.legend(loc="lower right", fontsize=8)
    _mark_procedure(telemetry, axes, options)
    return figure


def errors_plot(telemetry: Telemetry, options: PlotOptions, port_b) -> Figure:
    figure, axes = _figure(options, 4, 8.5, "Tracking errors (reference - sensed, from the log)")
    k = _decimate(telemetry, options.max_points)
    t = telemetry.time_s[k]
    errors = (("depth", "m", telemetry.ref_depth_m - sensed_depth_m(telemetry, port_b)),
              ("pitch", "rad", telemetry.ref_pitch_rad - telemetry.ahrs_pitch_rad),
              ("roll", "rad", telemetry.ref_roll_rad - telemetry.ahrs_roll_rad),
              ("yaw", "rad", wrap_angle(telemetry.ref_yaw_rad - telemetry.ahrs_yaw_rad)))
    for ax, (name, unit, error) in zip(axes, errors):
        ax.axhline(0.0, color="#888888", lw=0.8)
        ax.plot(t, error[k], color=RESPONSE, lw=0.9, label=f"{name} error")
        ax.set_ylabel(f"{name.capitalize()} ({unit})")
        ax.legend(loc="lower right", fontsize=8)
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
        path = out_dir / f"{stem}.png"
        FigureCanvasAgg(figure).print_png(str(path))
        paths.append(path)
    return paths
