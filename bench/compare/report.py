"""The comparison's figures and report.html: the log and the bench's median run overlaid, the RMS tables.

``DIR/compare.png``: depth (sensed, body origin), roll, pitch and yaw (AHRS) of the log and of the bench's
run nearest the median RMS errors, with the log's references, against simulated time; ``DIR/report.html``
the tables (overall and per stage: log, bench median and range, ratio, within the band), the verdicts
and the figure, self-contained (a PNG ``data:`` URI, every text escaped).
"""
from __future__ import annotations

import html
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure

from ..report.html import _table, fmt, style
from ..metrics import sensed_depth_m, wrap_angle
from ..metrics.signals import sensor_port
from ..telemetry import PROCEDURE, Telemetry
from ..scenario.loader import Scenario
from ..sweep.html import _png

LOG, BENCH, REFERENCE = "#c0392b", "#1f4e9c", "#222222"
LABELS = {"depth_m": "Depth (m)", "roll_rad": "Roll (rad)", "pitch_rad": "Pitch (rad)", "yaw_rad": "Yaw (rad)"}
SENSED = {"roll_rad": "ahrs_roll_rad", "pitch_rad": "ahrs_pitch_rad", "yaw_rad": "ahrs_yaw_rad"}
REFS = {"depth_m": "ref_depth_m", "roll_rad": "ref_roll_rad", "pitch_rad": "ref_pitch_rad", "yaw_rad": "ref_yaw_rad"}


def sensed(telemetry: Telemetry, axis: str, port_b) -> np.ndarray:
    """What the robot's sensors said of ``axis``: the body origin's depth from the pressure, or the AHRS angle."""
    return sensed_depth_m(telemetry, port_b) if axis == "depth_m" else telemetry[SENSED[axis]]


def overlay_figure(log: Telemetry, bench: Telemetry | None, scenario: Scenario, title: str) -> Figure:
    port_b = sensor_port(*(scenario.plant.get(k) for k in ("sensor_x", "sensor_y", "sensor_z")))
    fig = Figure(figsize=(11.0, 9.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    fig.suptitle(title)
    for ax, axis in zip(axes, ("depth_m", "roll_rad", "pitch_rad", "yaw_rad")):
        wrap = wrap_angle if axis == "yaw_rad" else np.asarray
        ax.plot(log.time_s, wrap(log[REFS[axis]]), color=REFERENCE, lw=1.0, ls="--", label="reference (log)")
        ax.plot(log.time_s, wrap(sensed(log, axis, port_b)), color=LOG, lw=0.8, label="log")
        if bench is not None:
            ax.plot(bench.time_s, wrap(sensed(bench, axis, port_b)), color=BENCH, lw=0.8, alpha=0.85,
                    label="bench (median run)")
        ax.set_ylabel(LABELS[axis])
        if axis == "depth_m":
            ax.invert_yaxis()
        for stage in log.stages()[1:]:
            ax.axvline(stage.start_s, color="#999999", lw=0.6)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8, frameon=False)
    axes[-1].set_xlabel("Time (s), the log's; grey lines: the log's stage changes")
    return fig


def _rmse_rows(log: Mapping[str, float], median: Mapping[str, float], spread: Mapping[str, list] | None,
               band: tuple[float, float]):
    rows, classes = [], []
    for axis in log:
        ratio = median[axis] / log[axis] if log[axis] and median[axis] is not None else None
        within = ratio is not None and band[0] <= ratio <= band[1]
        span = f"[{fmt(spread[axis][0])}, {fmt(spread[axis][1])}]" if spread else ""
        rows.append([axis, fmt(log[axis]), fmt(median[axis]), span, fmt(ratio), "yes" if within else "no"])
        classes.append("" if within else "failed")
    return rows, classes


def write_report(out: Path, doc: Mapping[str, Any], log: Telemetry, scenario: Scenario) -> list[Path]:
    """compare.png and report.html of the comparison in ``out`` (compare.json's ``doc``)."""
    bench = doc["bench"]
    median_id = bench.get("median_run")
    run = next((r for r in bench["runs"] if r["id"] == median_id), None)
    bench_t = Telemetry.load(out / run["dir"] / "telemetry.csv") if run else None
    title = (f"{Path(doc['log']['file']).name} vs the bench ({scenario.name}, the run nearest the median of "
             f"{len(bench['runs'])})")
    fig = overlay_figure(log, bench_t, scenario, title)
    png = out / "compare.png"
    fig.savefig(png, dpi=90)
    band = tuple(doc["band"])
    headers = ["axis", "log RMS", "bench median", "bench range", "ratio", f"within x[{band[0]:g}, {band[1]:g}]"]
    overall, classes = _rmse_rows(doc["log"]["rmse"], bench["rmse_median"], bench["rmse_range"], band)
    stage_tables = []
    for stage in PROCEDURE:
        rows, cls = _rmse_rows(doc["log"]["rmse_stages"][str(stage)], bench["rmse_stages_median"][str(stage)], None,
                               band)
        stage_tables.append(f"<h3>Stage {stage}</h3>" + _table(headers[:3] + headers[4:],
                                                               [r[:3] + r[4:] for r in rows], cls))
    runs = [[r["id"], str(r["seed"]), r["verdict"], r["run_verdict"], ", ".join(r["failed_bounds"]) or "-",
             f'<a href="{html.escape(r["dir"])}/summary.json">summary.json</a>'] for r in bench["runs"]]
    bounds = [[b["name"], fmt(b["value"]), "n/a" if b["passed"] is None else ("pass" if b["passed"] else "fail")]
              for b in doc["log"]["bounds"]]
    text = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>bench compare</title>
<style>{style()}</style></head><body>
<h1>{html.escape(Path(doc['log']['file']).name)} against the bench</h1>
<p>Scenario {html.escape(bench['scenario'])}; set-file {html.escape(str(bench['set_file'] or 'none'))};
seeds {html.escape(', '.join(str(s) for s in bench['seeds']))}.  The bench flew the log's setpoints
(<code>[pilot] kind = "log"</code>) with the controller in the loop; RMS errors of the sensed signals.</p>
<p>On the RMS bounds ({html.escape(', '.join(doc['compared_bounds']))}): the log
<b>{html.escape(doc['log']['verdict'])}</b>; the bench's pass rate {fmt(bench['pass_rate'])}
(verdict {html.escape(bench['verdict'])}); verdict predicted:
<b>{'yes' if doc['verdict_predicted'] else 'no'}</b>.  Every bound: the log {html.escape(doc['log']['judged_verdict'])}
(the bounds a log can judge), the bench's pass rate {fmt(bench['run_pass_rate'])} (where the replayed tilts took the
robot, the fingers may close on nothing: the grasp bounds follow the plane, not the log).</p>
<h2>RMS errors, each axis over its bound's window</h2>{_table(headers, overall, classes)}
{''.join(stage_tables)}
<h2>Time series</h2>{_png(fig)}
<h2>The log's bounds</h2>{_table(['bound', 'value', 'verdict'], bounds)}
<h2>The bench's runs</h2>{_table(['run', 'seed', 'RMS bounds', 'every bound', 'failed bounds', ''], runs)}
</body></html>
"""
    report = out / "report.html"
    report.write_text(text, encoding="utf-8")
    return [png, report]
