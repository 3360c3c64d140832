"""What ``bench replay`` and ``bench identify`` write: replay.json, the overlay plots, report.html, identify.json.

The figures are drawn on the Agg canvas (no GUI, no pyplot state), as :mod:`bench.report.plots`
does; report.html embeds them (one file, no network), as :mod:`bench.report.html` does.
"""
from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .recording import SIGNALS
from .replay import LEFT_OUT, Prediction

UNITS = {"depth_m": "m", "roll_rad": "rad", "pitch_rad": "rad", "yaw_rad": "rad", "p_radps": "rad/s",
         "q_radps": "rad/s", "r_radps": "rad/s"}


def replay_document(prediction: Prediction, horizon_s: float, scenario: str) -> dict:
    """replay.json: ``residual_rms`` per signal, the horizon, the signals, the segments."""
    rec = prediction.recording
    t = rec.time_s
    r = prediction.residuals()
    segments = []
    for i0, i1 in prediction.segments:
        part = r[i0:i1]
        segments.append({"start_s": float(t[i0]), "end_s": float(t[i1 - 1]),
                         "residual_rms": {name: _rms(part[:, i]) for i, name in enumerate(SIGNALS)}})
    return {"log": rec.source, "scenario": scenario, "horizon_s": horizon_s,
            "residual_rms": prediction.residual_rms(), "signals": {name: UNITS[name] for name in SIGNALS},
            "rotor_speeds": rec.rotor_source,
            "held_s": [rec.held_s[0], rec.held_s[1] if np.isfinite(rec.held_s[1]) else None]
            if rec.held_s is not None else None,
            "pool_left_out": dict(LEFT_OUT), "fmu_steps": prediction.steps, "segments": segments}


def _rms(values: np.ndarray) -> float | None:
    ok = np.isfinite(values)
    return float(np.sqrt(np.mean(values[ok] ** 2))) if ok.any() else None


def overlay_plots(prediction: Prediction, out_dir: Path) -> list[Path]:
    """One PNG per signal: recorded and predicted (each segment its own line), the restarts marked."""
    rec, t = prediction.recording, prediction.recording.time_s
    paths = []
    for i, name in enumerate(SIGNALS):
        figure = Figure(figsize=(11, 3.2), dpi=90)
        ax = figure.add_subplot()
        ax.plot(t, rec.sensed[:, i], color="0.35", linewidth=0.7, label="recorded")
        for j, (i0, i1) in enumerate(prediction.segments):
            ax.plot(t[i0:i1], prediction.predicted[i0:i1, i], color="tab:red", linewidth=0.9,
                    label="predicted (open loop from each restart)" if j == 0 else None)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{name} ({UNITS[name]})")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
        figure.tight_layout()
        path = out_dir / f"replay_{name}.png"
        FigureCanvasAgg(figure).print_png(str(path))
        paths.append(path)
    return paths


def _table(rows: Sequence[Sequence[object]], headers: Sequence[str]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_html(path: Path, title: str, sections: Mapping[str, str], images: Sequence[Path] = ()) -> Path:
    figures = "".join(f'<figure><img alt="{html.escape(p.stem)}" src="data:image/png;base64,'
                      f'{base64.b64encode(p.read_bytes()).decode("ascii")}"></figure>' for p in images)
    parts = "".join(f"<h2>{html.escape(k)}</h2>{v}" for k, v in sections.items())
    path.write_text(f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                    "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
                    "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}img{max-width:100%}</style>"
                    f"</head><body><h1>{html.escape(title)}</h1>{parts}{figures}</body></html>", encoding="utf-8")
    return path


def write_replay(out_dir: Path, prediction: Prediction, horizon_s: float, scenario: str) -> dict:
    """replay.json, replay_<signal>.png and report.html in ``out_dir``; the replay.json document."""
    doc = replay_document(prediction, horizon_s, scenario)
    images = overlay_plots(prediction, out_dir)
    rows = [(name, f"{doc['residual_rms'][name]:.4g}", UNITS[name]) for name in SIGNALS]
    write_html(out_dir / "report.html", f"Replay of {Path(doc['log']).name}", {
        "Residuals (predicted minus recorded)": _table(rows, ("signal", "RMS", "unit")),
        "Replay": _table([("scenario", scenario), ("horizon", f"{horizon_s} s"),
                          ("segments", len(doc["segments"])), ("rotor speeds", doc["rotor_speeds"]),
                          ("object held", doc["held_s"] or "never"),
                          ("pool left out", "; ".join(f"{k}: {v}" for k, v in LEFT_OUT.items()))],
                         ("", "")),
    }, images)
    _write_json(out_dir / "replay.json", doc)
    return doc


def write_identify(out_dir: Path, doc: Mapping, toml_text: str) -> None:
    """identify.json, identified.toml and report.html in ``out_dir``."""
    rows = []
    for key, p in doc["parameters"].items():
        if p["identifiable"]:
            rows.append((key, f"{p['initial']:.6g}", f"{p['value']:.6g}", f"[{p['ci95'][0]:.6g}, {p['ci95'][1]:.6g}]",
                         p["unit"]))
        else:
            rows.append((key, f"{p['initial']:.6g}", "not identifiable", p["reason"], p["unit"]))
    residuals = [(name, f"{doc['residual_rms_before'][name]:.4g}", f"{doc['residual_rms_after'][name]:.4g}")
                 for name in SIGNALS]
    write_html(out_dir / "report.html", "Identification", {
        "Parameters": _table(rows, ("key", "initial", "value", "95 % interval", "unit")),
        "Residual RMS": _table(residuals, ("signal", "before", "after")),
    })
    (out_dir / "identified.toml").write_text(toml_text, encoding="utf-8")
    _write_json(out_dir / "identify.json", doc)


def _write_json(path: Path, doc: Mapping) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(doc, indent=2, allow_nan=False, default=_plain) + "\n", encoding="utf-8")
    tmp.replace(path)


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if value == float("inf"):
        return None
    raise TypeError(f"not JSON: {value!r}")
