"""The self-contained ``report.html`` of a run.

One file, no network: the plots are embedded as base64 ``data:`` URIs, the
CSS is inline, and the zoomable panels (:mod:`bench.report.interactive`) are the
decimated telemetry as inline JSON drawn by an inline script (``tsplot.js``), no
library and no external reference.  The page is the packaged template
``report.html`` (``string.Template``) filled with HTML fragments built here;
every text from the run is escaped with :func:`html.escape` (in the JSON, as
unicode escapes).
"""
from __future__ import annotations

import base64
import html
import math
from itertools import repeat
from importlib import resources
from pathlib import Path
from string import Template
from typing import Iterable, Mapping, Sequence
from urllib.parse import quote

import numpy as np

from bench import __version__
from bench.report import interactive
from bench.metrics import StepResponse, step_responses
from bench.report.plots import PLOTS
from bench.telemetry.table import Telemetry

COMPARATORS = {"le": "\u2264", "lt": "<", "ge": "\u2265", "gt": ">", "eq": "=", "ne": "\u2260", "in": "in"}
VERDICT_CLASSES = {"pass": "pass", "fail": "fail", "error": "error"}


def template() -> Template:
    """The packaged page template (bench/report/report.html)."""
    return Template((resources.files("bench.report") / "report.html").read_text(encoding="utf-8"))


def style() -> str:
    """The pages' style sheet (bench/report/report.css), shared with the sweep's report."""
    return (resources.files("bench.report") / "report.css").read_text(encoding="utf-8")


def fmt(value: object) -> str:
    """A value for a table cell (escaped): numbers to 4 significant digits, None as a dash."""
    if value is None:
        return "\u2014"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "\u221e" if value > 0 else "-\u221e"
        return f"{value:.4g}"
    return html.escape(str(value))


def _table(headers: Sequence[str], rows: Iterable[Sequence[str]], classes: Iterable[str] | None = None,
           numeric: Sequence[int] = ()) -> str:
    """An HTML table of already escaped cells; ``numeric`` columns are right-aligned."""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = []
    for row, cls in zip(rows, classes or repeat("")):
        cells = "".join(f'<td class="num">{c}</td>' if i in numeric else f"<td>{c}</td>" for i, c in enumerate(row))
        body.append(f'<tr class="{cls}">{cells}</tr>' if cls else f"<tr>{cells}</tr>")
    if not body:
        body.append(f'<tr><td colspan="{len(headers)}" class="na">none</td></tr>')
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _kv_table(pairs: Iterable[tuple[str, object]]) -> str:
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{fmt(v)}</td></tr>" for k, v in pairs)
    return f'<table class="kv"><tbody>{rows}</tbody></table>'


# ---------------------------------------------------------------- sections
def run_table(summary: Mapping, telemetry: Telemetry) -> str:
    versions = summary.get("versions") or {}
    pairs = [
        ("scenario", summary.get("scenario")), ("scenario file", summary.get("scenario_file")),
        ("seed", summary.get("seed")),
        *((f"version of {name}", version) for name, version in versions.items()),
        ("simulated time (s)", summary.get("sim_time_s")), ("wall time (s)", summary.get("wall_time_s")),
        ("real-time factor", summary.get("real_time_factor")), *grasp_rows(summary, telemetry),
        ("telemetry rows", len(telemetry)),
    ]
    if summary.get("cut_short"):
        pairs.insert(pairs.index(("simulated time (s)", summary.get("sim_time_s"))) + 1,
                     ("cut short", summary["cut_short"]))
    if summary.get("bus"):
        pairs.insert(3, ("CAN bus", summary["bus"]))
    return _kv_table(pairs)


def grasp_rows(summary: Mapping, telemetry: Telemetry) -> list[tuple[str, object]]:
    """The grasp tries as the plots mark them (the pilot's ``try`` column: a try begins when he lines up
    on the object) and the try that held it (summary.json's grasp_tries; 0 when none did)."""
    made = int(np.max(telemetry["try"])) if "try" in telemetry and len(telemetry) else None
    held = summary.get("grasp_tries")
    captured = (f"try {int(held)}" if isinstance(held, (int, float)) and not isinstance(held, bool) and held > 0
                else "none (not held)")
    return [("grasp tries made", made), ("grasp held at", captured)] if made is not None else \
        [("grasp held at", captured)]


def limit_text(bound: Mapping) -> str:
    """The limit of a bound (escaped): "≤ 0.05", "≥ 1" or "in [1, 6]" for a min and max."""
    comparator, limit = str(bound.get("comparator", "")), bound.get("limit")
    if isinstance(limit, (list, tuple)) and len(limit) == 2:
        return f"in [{fmt(limit[0])}, {fmt(limit[1])}]"
    return f"{COMPARATORS.get(comparator, html.escape(comparator))} {fmt(limit)}"


def realtime_section(summary: Mapping) -> str:
    """A real-time run: step jitter (lateness behind the absolute deadline k h) and its histogram."""
    rt = summary.get("realtime") or {}
    if "jitter_p99_s" not in rt:
        return ""
    ms = {key: 1e3 * rt[key] for key in ("jitter_p50_s", "jitter_p99_s", "jitter_max_s")}
    table = _kv_table([("steps", rt.get("steps")), ("period (ms)", 1e3 * rt["period_s"]),
                       ("jitter p50 (ms)", ms["jitter_p50_s"]), ("jitter p99 (ms)", ms["jitter_p99_s"]),
                       ("jitter max (ms)", ms["jitter_max_s"]), ("missed deadlines", rt.get("missed_deadlines"))])
    hist = rt.get("jitter_histogram") or {}
    counts, edges = hist.get("counts") or [], hist.get("edges_s") or []
    peak = max(counts, default=0) or 1
    bars = "".join(f'<div style="height:{100 * math.log1p(c) / math.log1p(peak):.1f}%" '
                   f'title="{fmt(1e3 * e)} ms: {c} steps"></div>' for c, e in zip(counts, edges))
    axis = "".join(f"<span>{1e3 * e:g}</span>" for e in edges)
    return (f"<h2>Real time</h2>{table}<p>Step jitter histogram (steps per bin, log scale; bins from the "
            f"lateness in ms shown below; the last bin is one step and more):</p>"
            f'<div class="hist">{bars}</div><div class="hist-axis">{axis}</div>')


def bounds_table(bounds: Sequence[Mapping]) -> str:
    rows, classes = [], []
    for b in bounds:
        passed = b.get("passed")
        verdict = ('<span class="ok">PASS</span>' if passed else '<span class="ko">FAIL</span>'
                   if passed is not None else '<span class="na">not evaluated</span>')
        name = fmt(b.get("name")) + (f'<br><span class="na">{fmt(b["doc"])}</span>' if b.get("doc") else "")
        if b.get("note"):                   # not judged: the run ended before the stage it is about
            name += f'<br><span class="warn">{fmt(b["note"])}</span>'
        calibration = b.get("calibration") or {}
        if calibration.get("note"):         # what the bound is worth in this pool (bench.calibration.trust)
            kind = "na" if calibration.get("judges") else "warn"
            name += f'<br><span class="{kind}">{fmt(calibration["note"])}</span>'
        rows.append([name, f"<code>{fmt(b.get('metric'))}</code>", fmt(b.get("value")),
                     limit_text(b), fmt(b.get("unit")), verdict])
        classes.append("failed" if passed is False else "")
    return _table(["bound", "metric", "value", "limit", "unit", "verdict"], rows, classes, numeric=(2, 3))


def flatten(metrics: Mapping, prefix: str = "") -> list[tuple[str, object]]:
    """Nested metrics as (dotted name, value) pairs; lists (e.g. depth_steps) are left out."""
    pairs: list[tuple[str, object]] = []
    for name, value in metrics.items():
        if isinstance(value, Mapping):
            pairs.extend(flatten(value, f"{prefix}{name}."))
        elif not isinstance(value, (list, tuple)):
            pairs.append((f"{prefix}{name}", value))
    return pairs


def metric_unit(name: str, units: Mapping[str, str]) -> str:
    """The unit of a summary metric: registered by name (``max_depth_m``), or by its dotted name
    joined (``rmse.depth_m`` is ``rmse_depth_m``); "" when the registry does not know it."""
    unit = units.get(name) or units.get(name.replace(".", "_"), "")
    return "" if unit == "1" else unit


def metrics_table(metrics: Mapping) -> str:
    from bench.metrics import metric_units

    units = metric_units()
    rows = [[f"<code>{html.escape(name)}</code>", fmt(value), html.escape(metric_unit(name, units))]
            for name, value in flatten(metrics)]
    return _table(["metric", "value", "unit"], rows, numeric=(1,))


def steps_table(steps: Sequence[StepResponse]) -> str:
    if not steps:
        return ""
    rows = [[fmt(s.start_s), fmt(s.initial), fmt(s.final), fmt(s.size), fmt(s.overshoot_pct),
             fmt(s.settling_time_s)] for s in steps]
    headers = ["step at (s)", "from (m)", "to (m)", "size (m)", "overshoot (%)", "settling, 5 % (s)"]
    return "<h3>Depth reference steps</h3>" + _table(headers, rows, numeric=range(6))


def stages_table(summary: Mapping, telemetry: Telemetry) -> str:
    stages = summary.get("stages") or [
        {"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s} for s in telemetry.stages()]
    rows = []
    for s in stages:
        start, end = s.get("start_s"), s.get("end_s")
        duration = end - start if isinstance(start, (int, float)) and isinstance(end, (int, float)) else None
        rows.append([fmt(s.get("stage")), fmt(start), fmt(end), fmt(duration)])
    return _table(["stage", "start (s)", "end (s)", "duration (s)"], rows, numeric=(1, 2, 3))


def events_table(summary: Mapping, telemetry: Telemetry) -> str:
    events = summary.get("events") or [
        {"time_s": e.time_s, "kind": e.kind, "detail": e.detail} for e in telemetry.events()]
    rows = [[fmt(e.get("time_s")), fmt(e.get("kind")), fmt(e.get("detail"))] for e in events]
    return _table(["time (s)", "event", "detail"], rows, numeric=(0,))


def figures(images: Mapping[str, bytes]) -> str:
    parts = []
    for stem, png in images.items():
        doc = PLOTS[stem].__doc__ if stem in PLOTS else None
        caption = (doc or stem).strip().splitlines()[0]
        data = base64.b64encode(png).decode("ascii")
        parts.append(f'<figure><img alt="{html.escape(stem)}" src="data:image/png;base64,{data}">'
                     f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    return "\n".join(parts) or '<p class="na">no telemetry samples: nothing to plot</p>'


def files_list(files: Sequence[tuple[str, int]]) -> str:
    items = "".join(f'<li><a href="{html.escape(quote(name))}">{html.escape(name)}</a> '
                    f'<span class="na">({size:,} bytes)</span></li>' for name, size in files)
    return f"<ul>{items}</ul>"


def alerts(summary: Mapping, telemetry: Telemetry) -> str:
    parts = []
    if summary.get("error"):
        parts.append(f'<div class="alert">Error: {html.escape(str(summary["error"]))}</div>')
    if telemetry.truncated:
        parts.append('<div class="note">telemetry.csv ended in a partial row (the run aborted); it was left out.</div>')
    if summary.get("cut_short"):
        parts.append(f'<div class="note">Cut short: {html.escape(str(summary["cut_short"]))}; the bounds about '
                     'the stages it did not reach are not judged.</div>')
    if summary.get("verdict") == "error":
        parts.append('<div class="note">The run did not complete: telemetry and metrics cover it up to the fault.'
                     '</div>')
    return "\n".join(parts)


# ---------------------------------------------------------------- page
def render(summary: Mapping, telemetry: Telemetry, images: Mapping[str, bytes],
           files: Sequence[tuple[str, int]] = ()) -> str:
    """The report page: ``images`` maps plot stem -> PNG bytes, ``files`` lists (name, size in bytes)."""
    verdict = str(summary.get("verdict", "unknown"))
    scenario = str(summary.get("scenario", "unnamed scenario"))
    steps = step_responses(telemetry) if telemetry.has("ref_depth_m", "depth_m", "stage") else []
    subtitle = (f"UDrobot grasp procedure (Section 5.1) &middot; seed {fmt(summary.get('seed'))} &middot; "
                f"{fmt(summary.get('sim_time_s'))} s simulated")
    return template().substitute(
        title=html.escape(f"{scenario}: {verdict}"),
        style=style(),
        heading=html.escape(scenario),
        verdict=html.escape(verdict),
        verdict_class=VERDICT_CLASSES.get(verdict, "unknown"),
        subtitle=subtitle,
        alerts=alerts(summary, telemetry),
        run_table=run_table(summary, telemetry),
        realtime=realtime_section(summary),
        bounds_table=bounds_table(summary.get("bounds") or []),
        metrics_table=metrics_table(summary.get("metrics") or {}),
        steps_table=steps_table(steps),
        stages_table=stages_table(summary, telemetry),
        events_table=events_table(summary, telemetry),
        interactive=interactive.section(summary, telemetry),
        figures=figures(images),
        files_list=files_list(files),
        bench_version=html.escape(__version__),
    )


def write_html(path: str | Path, summary: Mapping, telemetry: Telemetry, plots: Sequence[Path] = ()) -> Path:
    """Write ``report.html`` at ``path`` embedding the PNG files ``plots``; links every file beside it."""
    path = Path(path)
    images = {p.stem: p.read_bytes() for p in plots}
    files = [(p.name, p.stat().st_size) for p in sorted(path.parent.iterdir()) if p.is_file() and p != path]
    path.write_text(render(summary, telemetry, images, files), encoding="utf-8")
    return path
