"""Numbers, pictures and documents of a recorded run (``bench report DIR``).

A run directory holds ``summary.json`` and ``telemetry.csv`` written by the
co-simulation master; :func:`write_report` turns them into the plots
(``depth.png``, ``attitude.png``, ``thrusters.png``, ``path.png``), a
self-contained ``report.html`` and a ``junit.xml``, from those two files
alone, also for a run that aborted (verdict "error").

The outputs are the list :data:`OUTPUTS` of functions ``(run_dir, summary, telemetry) ->
[paths written]``, run in order (report.html comes last: it links every file beside it);
a new output is one function added to the list.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable, Mapping, Sequence

from bench.errors import BadInput
from bench.metrics.signals import sensor_port
from bench.report.junit import write_junit
from bench.report.options import PlotOptions, Zone, fault_windows
from bench.telemetry.table import Telemetry, TelemetryError

__all__ = ["NO_REPORT", "OUTPUTS", "Output", "RUN_OUTPUTS", "ReportError", "fault_windows", "load_summary",
           "plot_options", "write_report", "Telemetry", "TelemetryError"]

SUMMARY = "summary.json"
TELEMETRY = "telemetry.csv"
VERDICTS = ("pass", "fail", "error")


class ReportError(BadInput):
    """A run directory that cannot be reported on (missing or unreadable files); the CLI exits 2."""


def load_summary(path: str | Path) -> dict:
    """Read and check a ``summary.json``: an object with a verdict and, if present, a list of bounds."""
    path = Path(path)
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{path.parent}: no {path.name} (is this a run directory?)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(f"{path}: cannot read: {exc}") from exc
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path}: not valid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from exc
    if not isinstance(summary, dict):
        raise ReportError(f"{path}: expected a JSON object, found {type(summary).__name__}")
    if summary.get("verdict") not in VERDICTS:
        raise ReportError(f"{path}: verdict must be one of {', '.join(VERDICTS)}, found {summary.get('verdict')!r}")
    bounds = summary.get("bounds", [])
    if not isinstance(bounds, list) or not all(isinstance(b, dict) for b in bounds):
        raise ReportError(f"{path}: bounds must be a list of objects")
    for key in ("metrics", "versions"):
        if not isinstance(summary.get(key, {}), dict):
            raise ReportError(f"{path}: {key} must be an object")
    return summary


def _target(summary: Mapping) -> Zone | None:
    """The release zone: summary["target"] = {x_m, y_m, radius_m}, or the parameters of a
    release_in_zone bound, or a release_distance_m bound (its limit is the radius)."""
    target = summary.get("target")
    if isinstance(target, Mapping):
        return Zone(float(target["x_m"]), float(target["y_m"]), float(target.get("radius_m", 0.0)))
    for bound in summary.get("bounds") or []:
        params = bound.get("params") or {}
        if {"target_x_m", "target_y_m"} <= set(params):
            radius = params.get("radius_m", bound.get("limit") if bound.get("metric") == "release_distance_m" else 0.0)
            return Zone(float(params["target_x_m"]), float(params["target_y_m"]), float(radius or 0.0))
    return None


def plot_options(summary: Mapping) -> PlotOptions:
    """Plot options from a summary: title, target zone, the floor depth of the run's [plant]
    overrides (``plant = {floor_depth: ..}``, else udrobot.toml) and, if given as
    ``pool = {x_m: [..], y_m: [..]}``, the walls (else a 4 m x 2 m pool centred on the origin)."""
    pool = summary.get("pool") or {}
    try:
        walls = {f"pool_{axis}": tuple(float(v) for v in pool[axis]) for axis in ("x_m", "y_m") if axis in pool}
        if any(len(w) != 2 or not w[0] < w[1] for w in walls.values()):
            raise ValueError(f"walls {walls} are not [min, max] pairs")
        plant = summary.get("plant") or {}
        floor = plant.get("floor_depth")
        port = {f"sensor_{axis}": float(plant[f"sensor_{axis}"]) for axis in "xyz" if f"sensor_{axis}" in plant}
        return PlotOptions(title=str(summary.get("scenario", "")), target=_target(summary),
                           floor_depth_m=None if floor is None else float(floor), faults=fault_windows(summary),
                           sensor_port_m=sensor_port(**port), **walls)
    except (KeyError, TypeError, ValueError) as exc:
        raise ReportError(f"summary.json: bad pool or target ({exc}); expected pool = {{x_m: [min, max], "
                          f"y_m: [min, max]}} and target = {{x_m, y_m, radius_m}} in m") from exc


#: One output of a report: ``(run_dir, summary, telemetry) -> [paths written]``.
Output = Callable[[Path, Mapping, Telemetry], Sequence[Path]]


def plots_output(run_dir: Path, summary: Mapping, telemetry: Telemetry) -> list[Path]:
    """Every plot of PLOTS: depth.png, attitude.png, thrusters.png, ... (none for a recording without samples)."""
    from bench.report.plots import write_plots     # matplotlib: imported by the outputs that draw

    return write_plots(telemetry, run_dir, plot_options(summary))


def paper_plots_output(run_dir: Path, summary: Mapping, telemetry: Telemetry) -> list[Path]:
    """The paper's figures (plots.PAPER_PLOTS: depth, attitude, the top view); the others on request."""
    from bench.report.plots import PAPER_PLOTS, write_plots

    return write_plots(telemetry, run_dir, plot_options(summary), stems=PAPER_PLOTS)


def junit_output(run_dir: Path, summary: Mapping, telemetry: Telemetry) -> list[Path]:
    """junit.xml: one test case per bound."""
    return [write_junit(run_dir / "junit.xml", summary)]


def html_output(run_dir: Path, summary: Mapping, telemetry: Telemetry) -> list[Path]:
    """report.html, embedding the plots of this recording and linking every file beside it."""
    from bench.report.html import write_html
    from bench.report.plots import PLOTS

    plots = [run_dir / f"{stem}.png" for stem in PLOTS] if len(telemetry) else []
    return [write_html(run_dir / "report.html", summary, telemetry, [p for p in plots if p.is_file()])]


#: The outputs of ``bench report``, in the order they are written.
OUTPUTS: tuple[Output, ...] = (plots_output, junit_output, html_output)
#: What ``bench run`` writes after summary.json: the paper's figures, junit.xml, report.html (whose zoomable
#: panels show the signals of the other figures; ``bench report DIR`` draws those too).
RUN_OUTPUTS: tuple[Output, ...] = (paper_plots_output, junit_output, html_output)
#: What ``bench run --no-report`` and a sweep's runs without ``reports`` write: junit.xml.
NO_REPORT: tuple[Output, ...] = (junit_output,)


def write_report(run_dir: str | Path, outputs: Sequence[Output] = OUTPUTS,
                 telemetry: Telemetry | None = None) -> list[Path]:
    """Run every output of ``outputs`` over a run directory; returns the paths written, in order.
    ``telemetry``: its telemetry.csv already loaded (default: loaded here).

    Raises :class:`ReportError` when summary.json or telemetry.csv is missing or unreadable.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ReportError(f"{run_dir}: not a directory")
    summary = load_summary(run_dir / SUMMARY)
    if not (run_dir / TELEMETRY).is_file():
        raise ReportError(f"{run_dir}: no {TELEMETRY} (is this a run directory?)")
    try:
        telemetry = telemetry if telemetry is not None else Telemetry.load(run_dir / TELEMETRY)
        return [path for output in outputs for path in output(run_dir, summary, telemetry)]
    except TelemetryError as exc:
        raise ReportError(str(exc)) from exc
    except OSError as exc:
        raise ReportError(f"{run_dir}: cannot write the report: {exc}") from exc
