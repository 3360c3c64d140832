"""The sweep's self-contained ``report.html``: pass rates with confidence intervals, the
distribution of each metric against its limit (ECDF), each metric against each varied
value (sensitivity), and the worst runs linked to their own reports.

No network, no JavaScript: the figures are PNG ``data:`` URIs (matplotlib's
object API, no pyplot state); every text is escaped.  The style sheet is the run
report's (bench/report/report.css).  A metric that is 0 in every run (no node-id
conflict, no floor impact) gets no panel, only a line saying so.
"""
from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path
from typing import Mapping, Sequence
from urllib.parse import quote

import numpy as np
from matplotlib.figure import Figure

from ..report.html import _table, fmt, style
from .results import not_judging, requirement_text
from .stats import wilson_interval

#: Font sizes of the figures (pt), at 100 dpi: as legible as the page's text.
TITLE_PT, LABEL_PT, TICK_PT = 11, 10, 9
#: The class of a run's row by its verdict (the run report's table style).
ROW_CLASSES = {"fail": "failed", "error": "errored", "pass": ""}


def _png(fig: Figure) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, facecolor="white")
    return f'<figure><img alt="" src="data:image/png;base64,{base64.b64encode(buffer.getvalue()).decode()}"></figure>'


def _limits(metric: str, runs: Sequence[dict], requirements: Sequence[dict]) -> list[tuple[str, float]]:
    """The bound limits and requirement limits on ``metric`` (label, value)."""
    out = set()
    for r in runs:
        for b in r["bounds"]:
            if b["metric"] == metric:
                limit = b["limit"]
                out.update((f"{b['name']} limit", float(v)) for v in (limit if isinstance(limit, list) else [limit]))
    out.update((q["name"], float(q["limit"])) for q in requirements if q.get("metric") == metric)
    return sorted(out)


def watched_metrics(runs: Sequence[dict], requirements: Sequence[dict]) -> list[str]:
    """The metrics a bound or a requirement limits."""
    names = {b["metric"] for r in runs for b in r["bounds"]} | {q["metric"] for q in requirements if q.get("metric")}
    return sorted(names)


def always_zero(runs: Sequence[dict], metrics: Sequence[str]) -> list[str]:
    """The metrics that are 0 in every run that has them (a panel of them would show nothing)."""
    out = []
    for metric in metrics:
        values = _values(runs, metric)
        finite = values[np.isfinite(values)]
        if finite.size and not finite.any():
            out.append(metric)
    return out


def _style(ax, title: str, xlabel: str = "", ylabel: str = "") -> None:
    ax.set_title(title, fontsize=TITLE_PT)
    ax.set_xlabel(xlabel, fontsize=LABEL_PT)
    ax.set_ylabel(ylabel, fontsize=LABEL_PT)
    ax.tick_params(labelsize=TICK_PT)
    ax.grid(alpha=0.3)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _values(runs: Sequence[dict], metric: str) -> np.ndarray:
    return np.array([v if isinstance(v := r["metrics"].get(metric), (int, float)) and v is not None else np.nan
                     for r in runs], dtype=float)


def ecdf_figure(runs: Sequence[dict], metrics: Sequence[str], requirements: Sequence[dict]) -> str:
    if not metrics or not runs:
        return ""
    cols = min(3, len(metrics))
    rows = math.ceil(len(metrics) / cols)
    fig = Figure(figsize=(4.4 * cols, 3.3 * rows), layout="constrained", facecolor="white")
    for i, metric in enumerate(metrics):
        ax = fig.add_subplot(rows, cols, i + 1)
        values = np.sort(_values(runs, metric)[np.isfinite(_values(runs, metric))])
        if values.size:                    # from 0 at the smallest value; runs without the value never reach 1
            ax.step(np.r_[values[0], values], np.r_[0.0, np.arange(1, values.size + 1) / len(runs)], where="post",
                    marker=".", label="runs")
        for label, limit in _limits(metric, runs, requirements):
            ax.axvline(limit, color="red", linestyle="--", linewidth=1, label=label)
        ax.legend(fontsize=TICK_PT - 1, loc="lower right")
        _style(ax, f"{metric} ({values.size} of {len(runs)} runs)", _unit_label(runs, metric),
               "fraction of runs \u2264 x")
        ax.set_ylim(0, 1.02)
    return _png(fig)


def _unit_label(runs: Sequence[dict], metric: str) -> str:
    """"value (unit)" of a metric, its unit from a bound on it."""
    unit = next((b["unit"] for r in runs for b in r["bounds"] if b["metric"] == metric), "")
    return f"value ({unit})" if unit and unit != "1" else "value"


def sensitivity_figures(runs: Sequence[dict], metrics: Sequence[str]) -> str:
    keys = sorted({k for r in runs for k, v in r["varied"].items() if isinstance(v, (int, float))})
    parts = []
    colours = {"pass": "tab:green", "fail": "tab:red", "error": "tab:orange"}
    for key in keys:
        x = np.array([float(r["varied"].get(key, np.nan)) for r in runs])
        cols = min(3, max(len(metrics), 1))
        rows = math.ceil(len(metrics) / cols)
        fig = Figure(figsize=(4.4 * cols, 3.1 * rows), layout="constrained", facecolor="white")
        fig.suptitle(f"each metric against {key} (green pass, red fail, orange error)", fontsize=TITLE_PT + 1)
        for i, metric in enumerate(metrics):
            ax = fig.add_subplot(rows, cols, i + 1)
            ax.scatter(x, _values(runs, metric), s=16, c=[colours[r["verdict"]] for r in runs])
            _style(ax, metric, key, _unit_label(runs, metric))
        parts.append(_png(fig))
    return "".join(parts)


def _margin(run: dict) -> float:
    """How far the run's worst bound is beyond (> 0) or inside (< 0) its limit, relative to the limit."""
    worst = -math.inf
    for b in run["bounds"]:
        value, limit = b["value"], b["limit"]
        if value is None:
            return math.inf
        for side, lim in ((("le", limit[1]), ("ge", limit[0])) if isinstance(limit, list)
                          else ((b["comparator"], limit),)):
            excess = value - lim if side == "le" else lim - value
            worst = max(worst, excess / max(abs(lim), 1e-12))
    return worst


def worst_runs(runs: Sequence[dict], count: int) -> list[dict]:
    """Errors first, then failures, then by the margin of their worst bound."""
    rank = {"error": 2, "fail": 1, "pass": 0}
    return sorted(runs, key=lambda r: (-rank[r["verdict"]], -_margin(r), r["id"]))[:count]


def _pass_rates(runs: Sequence[dict]) -> str:
    rows, notes = [], not_judging(runs)
    for scenario in sorted({r["scenario"] for r in runs}):
        mine = [r for r in runs if r["scenario"] == scenario]
        names = ["verdict"] + sorted({b["name"] for r in mine for b in r["bounds"]})
        for name in names:
            k = sum((r["verdict"] == "pass") if name == "verdict" else
                    any(b["name"] == name and b["passed"] for b in r["bounds"]) for r in mine)
            low, high = wilson_interval(k, len(mine), 0.95)
            note = notes.get((scenario, name))
            label = fmt(name) + (f'<br><span class="warn">{fmt(note)}</span>' if note else "")
            rows.append([fmt(scenario), label, f"{k}/{len(mine)}", f"{100 * k / len(mine):.1f} %",
                         f"{100 * low:.1f}-{100 * high:.1f} %"])
    return _table(["scenario", "bound", "passed", "rate", "95 % CI (Wilson)"], rows, numeric=(2, 3, 4))


def _worst_table(runs: Sequence[dict], out: Path) -> str:
    """The runs, each linked to its report.html, or to its summary.json where it has none."""
    rows, classes = [], []
    for r in runs:
        why = r["error"] or "; ".join(f"{b['name']} = {fmt(b['value'])} (limit {fmt(b['limit'])})"
                                      for b in r["bounds"] if not b["passed"]) or "all bounds passed"
        target = r["report"] if (out / r["report"]).is_file() else f"{r['dir']}/summary.json"
        link = f'<a href="{quote(target)}">{html.escape(r["id"])}</a>'
        varied = ", ".join(f"{html.escape(k)} = {fmt(v)}" for k, v in r["varied"].items())
        rows.append([link, fmt(r["verdict"]), fmt(r["seed"]), varied, html.escape(why)])
        classes.append(ROW_CLASSES.get(r["verdict"], ""))
    return _table(["run", "verdict", "seed", "varied", "why"], rows, classes)


def write_html(out: Path, header: Mapping, runs: Sequence[dict], requirements: Sequence[dict], sweep) -> Path:
    """report.html of the sweep in ``out``."""
    watched = watched_metrics(runs, requirements)
    zero = always_zero(runs, watched)
    metrics = [m for m in watched if m not in zero]
    req_rows = [[fmt(q["name"]), '<span class="ok">PASS</span>' if q["passed"] else '<span class="ko">FAIL</span>',
                 html.escape(requirement_text(q))] for q in requirements]
    zero_note = (f'<p class="na">0 in every run (no panel): {", ".join(f"<code>{html.escape(m)}</code>" for m in zero)}'
                 f"</p>" if zero else "")
    reports = ("" if any((out / r["report"]).is_file() for r in runs) else
               '<p class="na">The runs have no report.html of their own (the sweep\'s <code>reports</code> is '
               "false): <code>bench report RUN_DIR</code> makes one; the links open their summary.json.</p>")
    body = [
        f"<h1>Sweep {html.escape(str(header['sweep']))}</h1>",
        f"<p class=\"subtitle\">{html.escape(str(header['file']))}: {len(runs)} of {header['planned']} runs, "
        f"{html.escape(header['status'])}, "
        f"on {html.escape(str(header['engine']))}; {header['wall_time_s']:.1f} s of wall time, "
        f"{header['runs_wall_time_s']:.1f} s in the runs.</p>",
        "<h2>Requirements</h2>",
        _table(["requirement", "verdict", "value"], req_rows, ["" if q["passed"] else "failed" for q in requirements]),
        "<h2>Pass rates</h2>", _pass_rates(runs) if runs else "<p>no runs</p>",
        "<h2>Worst runs</h2>", reports, _worst_table(worst_runs(runs, sweep.header.worst), out),
        "<h2>Distributions (ECDF) against the limits</h2>", zero_note, ecdf_figure(runs, metrics, requirements),
        "<h2>Sensitivity</h2>", sensitivity_figures(runs, metrics) or "<p>nothing varied</p>",
    ]
    page = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>sweep "
            f"{html.escape(str(header['sweep']))}</title><style>{style()}</style></head><body><main>{''.join(body)}"
            f"</main></body></html>\n")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
