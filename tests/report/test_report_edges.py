"""What the report shows: paper-style PNGs (white, units, labels clear of the data), the sensed depth the
bounds use, grasp tries counted as the plots mark them, flat ESC panels left out, panels with a sane
axis, the outputs of ``bench run`` and ``bench report``, and the sweep report."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from bench.report import NO_REPORT, OUTPUTS, RUN_OUTPUTS, load_summary, plot_options, write_report
from bench.report import interactive
from bench.report.html import render
from bench.metrics.signals import sensed_depth_m, sensor_port
from bench.report.plots import PAPER_PLOTS, PLOTS, PlotOptions, depth_plot, escs_plot, minmax_decimate, write_plots
from bench.report.synthetic import synthetic_telemetry, write_synthetic_run
from bench.telemetry.table import Telemetry
from bench.sweep.html import always_zero, write_html as write_sweep_html


@pytest.fixture(scope="module")
def telemetry() -> Telemetry:
    return synthetic_telemetry(np.random.default_rng(11), duration_s=60.0)


@pytest.fixture()
def run_dir(tmp_path, telemetry) -> Path:
    return write_synthetic_run(tmp_path / "run", telemetry)


def data_axes(figure):
    return list(figure.axes)


def test_every_time_figure_is_white_with_a_unit_on_every_axis_and_its_labels_above_the_data(telemetry):
    options = plot_options(json.loads(json.dumps({"scenario": "synthetic", "verdict": "pass"})))
    for stem, plot in PLOTS.items():
        figure = plot(telemetry, options)
        if figure is None:
            continue
        assert figure.get_facecolor()[:3] == (1.0, 1.0, 1.0), stem
        for ax in data_axes(figure):
            assert re.search(r"\(.+\)", ax.get_ylabel()), (stem, ax.get_ylabel())
        if stem != "path":                                                    # the map marks grasp and release
            assert not any(ax.texts for ax in data_axes(figure)), stem          # no label on the data
            assert data_axes(figure)[-1].get_xlabel() == "Time (s)"
            top = data_axes(figure)[0].get_position().y1               # the strip: above the panels
            above = [t for t in figure.texts if t.get_position()[1] > top and t.get_text() != figure.get_suptitle()]
            labels = [t.get_text().strip() for t in above]
            assert {"1", "2", "3", "4", "try 1", "try 2", "grasp", "release"} <= set(labels), (stem, labels)


def test_the_depth_plot_draws_the_sensed_depth_the_bounds_use_not_the_ports(telemetry):
    figure = depth_plot(telemetry, PlotOptions())
    (ax,) = data_axes(figure)
    lines = {line.get_label(): line for line in ax.get_lines()}
    sensed = lines["sensed depth\n(port corrected)"]
    t, expected = minmax_decimate(telemetry.time_s, {"z": sensed_depth_m(telemetry, sensor_port())},
                                  PlotOptions().max_points)
    np.testing.assert_allclose(sensed.get_xdata(), t)
    np.testing.assert_allclose(sensed.get_ydata(), expected["z"])
    assert "true depth" in lines and not any(label == "depth sensor" for label in lines)


def test_emulated_escs_whose_status_never_changes_get_no_panel_or_no_figure(tmp_path, telemetry):
    columns = {name: np.array(telemetry[name]) for name in telemetry.names}
    figure = escs_plot(Telemetry(columns), PlotOptions())
    assert [ax.get_ylabel() for ax in data_axes(figure)] == ["Current (A)"]    # voltage, temperature, errors flat
    for i in range(1, 5):
        columns[f"esc{i}_current_A"] = np.full(len(telemetry), 1.5)
    flat = Telemetry(columns)
    assert escs_plot(flat, PlotOptions()) is None
    (tmp_path / "escs.png").write_bytes(b"old")
    written = write_plots(flat, tmp_path)
    assert not (tmp_path / "escs.png").exists() and tmp_path / "depth.png" in written


def test_bench_run_writes_the_papers_figures_and_bench_report_every_one(run_dir):
    paths = write_report(run_dir, RUN_OUTPUTS)
    assert sorted(p.name for p in paths if p.suffix == ".png") == sorted(f"{s}.png" for s in PAPER_PLOTS)
    page = (run_dir / "report.html").read_text()
    assert page.count("data:image/png;base64,") == len(PAPER_PLOTS)
    for path in paths:
        if path.suffix == ".png":
            with Image.open(path) as image:
                assert image.mode == "RGB" and image.size[0] == 1000        # 10 in at 100 dpi, no alpha
    everything = write_report(run_dir, OUTPUTS)
    assert {p.stem for p in everything if p.suffix == ".png"} == set(PLOTS)
    assert [p.name for p in write_report(run_dir, NO_REPORT)] == ["junit.xml"]


def test_the_run_table_counts_grasp_tries_as_the_plots_mark_them(run_dir, telemetry):
    summary = load_summary(run_dir / "summary.json")
    page = render(summary, telemetry, {})
    assert re.search(r"<th>grasp tries made</th><td>2</td>", page)
    assert re.search(r"<th>grasp held at</th><td>try 2</td>", page)
    summary["grasp_tries"] = 0
    assert re.search(r"<th>grasp held at</th><td>none \(not held\)</td>", render(summary, telemetry, {}))


def test_a_cut_short_run_says_so_on_its_page(run_dir, telemetry):
    summary = load_summary(run_dir / "summary.json")
    summary["cut_short"] = "the run ended in stage 1 (duration_s = 60 s), before stage 4, the procedure's last"
    summary["bounds"][0].update(value=None, passed=False, note="not judged: the run ended in stage 1")
    page = render(summary, telemetry, {})
    assert "Cut short: the run ended in stage 1" in page and "not judged: the run ended in stage 1" in page


def test_the_zoomable_panels_show_the_sensed_depth_and_keep_a_flat_gripper_on_a_sane_axis(telemetry):
    summary = {"scenario": "synthetic", "verdict": "pass"}
    document = interactive.payload(summary, telemetry)
    depth = document["panels"][0]
    sensed = next(s for s in depth["series"] if s["column"] == interactive.SENSED_DEPTH)
    assert sensed["label"] == "sensed depth (port corrected)" and sensed["unit"] == "m"
    values = np.array(sensed["v"], dtype=float) * sensed["quantum"]
    np.testing.assert_allclose(values, sensed_depth_m(telemetry, sensor_port()), atol=sensed["quantum"])
    gripper = next(p for p in document["panels"] if p["title"].startswith("Gripper"))
    assert gripper["include"] == [0.0, 1.0]
    assert all(p["min_span"] > 0 for p in document["panels"])


def test_quantised_values_are_integers_and_non_finite_ones_null():
    assert interactive._quantise(np.array([0.00014, -0.2, np.nan, np.inf]), 1e-4) == [1, -2000, None, None]


def test_the_sweep_report_shares_the_style_drops_always_zero_metrics_and_links_what_exists(tmp_path):
    runs = []
    for i, verdict in enumerate(("pass", "fail")):
        run = tmp_path / "runs" / f"r{i}"
        run.mkdir(parents=True)
        (run / "summary.json").write_text("{}")
        runs.append({"id": f"r{i}", "scenario": "descent", "varied": {"plant.tether_k": 0.03 * (i + 1)}, "seed": i,
                     "verdict": verdict, "error": None, "dir": f"runs/r{i}", "report": f"runs/r{i}/report.html",
                     "metrics": {"rmse_depth_m": 0.05 + 0.1 * i, "node_id_conflicts": 0.0},
                     "bounds": [{"name": "depth RMS error", "metric": "rmse_depth_m", "value": 0.05 + 0.1 * i,
                                 "limit": 0.1, "comparator": "le", "unit": "m", "passed": verdict == "pass"},
                                {"name": "no node-id conflict", "metric": "node_id_conflicts", "value": 0.0,
                                 "limit": 0.0, "comparator": "le", "unit": "1", "passed": True}]})
    (tmp_path / "runs" / "r0" / "report.html").write_text("<html></html>")
    assert always_zero(runs, ["node_id_conflicts", "rmse_depth_m"]) == ["node_id_conflicts"]
    header = {"sweep": "tiny", "file": "tiny.toml", "planned": 2, "status": "complete", "engine": "local pool",
              "wall_time_s": 1.0, "runs_wall_time_s": 1.0}
    sweep = type("Sweep", (), {"header": type("Header", (), {"worst": 8})()})()
    page = write_sweep_html(tmp_path, header, runs, [], sweep).read_text()
    assert "tsp-read" in page and "<main>" in page                     # the run report's style sheet
    assert "0 in every run (no panel): <code>node_id_conflicts</code>" in page
    assert page.count("data:image/png;base64,") == 2                   # the ECDF and one sensitivity figure
    assert 'href="runs/r0/report.html"' in page and 'href="runs/r1/summary.json"' in page
