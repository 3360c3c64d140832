"""write_report on synthetic run directories: plots, report.html, junit.xml, partial runs, bad input."""
from __future__ import annotations

import base64
import json
import re
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib.image import imread

from bench.report import ReportError, plot_options, write_report
from bench.report.html import render
from bench.report.junit import build
from bench.report.synthetic import synthetic_telemetry, write_synthetic_run
from bench.telemetry.table import COLUMNS, Telemetry

PLOT_FILES = ("depth.png", "attitude.png", "thrusters.png", "escs.png", "errors.png", "gripper.png", "path.png")


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A complete synthetic run of 4,000 rows (40 s), reported once for the module."""
    run_dir = write_synthetic_run(tmp_path_factory.mktemp("run"),
                                  synthetic_telemetry(np.random.default_rng(7), duration_s=40.0))
    return run_dir, write_report(run_dir), json.loads((run_dir / "summary.json").read_text())


def test_writes_plots_html_and_junit(run):
    run_dir, written, _ = run
    assert sorted(p.name for p in written) == sorted([*PLOT_FILES, "report.html", "junit.xml"])
    assert all(p.parent == run_dir and p.stat().st_size > 0 for p in written)


@pytest.mark.parametrize("name", PLOT_FILES)
def test_plots_are_valid_images_of_sensible_size(run, name):
    path = run[0] / name
    width, height = png_size(path.read_bytes())
    assert 700 <= width <= 2000 and 300 <= height <= 1200
    pixels = imread(path)
    assert pixels.shape[:2] == (height, width)
    assert pixels[..., :3].std() > 0.05          # not a blank canvas


def test_html_is_self_contained_with_verdict_bounds_and_images(run):
    run_dir, _, summary = run
    page = (run_dir / "report.html").read_text()
    assert summary["verdict"] == "fail"           # the synthetic run needs 2 tries, the bound allows 1
    assert re.search(r'class="badge fail">fail<', page)
    for bound in summary["bounds"]:
        assert bound["name"] in page and bound["metric"] in page
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == len(PLOT_FILES)
    assert all(png_size(base64.b64decode(img)) for img in images)
    assert "http://" not in page and "https://" not in page and not re.search(r"<script[^>]*\bsrc=", page)
    assert page.count('<script type="application/json" id="tsplot-data">') == 1    # the zoomable panels
    for name in ("telemetry.csv", "summary.json", "junit.xml", "depth.png"):
        assert f'href="{name}"' in page
    assert "Depth reference steps" in page and "grasp try 2" in page


def test_junit_has_one_testcase_per_bound_and_the_failures(run):
    run_dir, _, summary = run
    suite = ET.parse(run_dir / "junit.xml").getroot().find("testsuite")
    cases = suite.findall("testcase")
    failed = [b for b in summary["bounds"] if not b["passed"]]
    assert len(cases) == len(summary["bounds"]) == int(suite.get("tests"))
    assert int(suite.get("failures")) == len(failed) >= 1
    assert suite.get("errors") == "0"
    messages = {c.get("name"): c.find("failure").get("message") for c in cases if c.find("failure") is not None}
    assert set(messages) == {b["name"] for b in failed}
    assert messages["grasp tries"] == "grasp_tries = 2, limit <= 1"


def test_report_is_regenerated_from_the_files_alone(run):
    run_dir, _, _ = run
    before = (run_dir / "junit.xml").read_bytes()
    (run_dir / "report.html").unlink()
    write_report(run_dir)
    assert (run_dir / "report.html").is_file() and (run_dir / "junit.xml").read_bytes() == before


def test_partial_run_that_aborted_still_reports(tmp_path):
    full = synthetic_telemetry(np.random.default_rng(8), duration_s=40.0)
    cut = 2500                                     # the fault at 25 s, during the grasp stage
    partial = Telemetry({name: full[name][:cut] for name in full}, "<partial>")
    write_synthetic_run(tmp_path, partial, error="FMU doStep failed at t=25.00 s: <NaN> in state")
    with open(tmp_path / "telemetry.csv", "a") as f:
        f.write("25.0,2,1,1.8")                   # and the master died mid-row
    written = write_report(tmp_path)
    assert {p.name for p in written} >= {"report.html", "junit.xml", *PLOT_FILES}
    page = (tmp_path / "report.html").read_text()
    assert 'class="badge error">error<' in page
    assert "FMU doStep failed at t=25.00 s: &lt;NaN&gt; in state" in page
    assert "partial row" in page
    suite = ET.parse(tmp_path / "junit.xml").getroot().find("testsuite")
    assert suite.get("errors") == "1" and suite.get("tests") == "1"
    error = suite.find("testcase/error")
    assert "doStep failed" in error.get("message")


def test_run_without_samples_reports_without_plots(tmp_path):
    (tmp_path / "telemetry.csv").write_text(",".join(COLUMNS) + "\n")
    summary = {"scenario": "ball", "verdict": "error", "error": "controller did not start", "bounds": []}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    written = write_report(tmp_path)
    assert sorted(p.name for p in written) == ["junit.xml", "report.html"]
    page = (tmp_path / "report.html").read_text()
    assert "nothing to plot" in page and "controller did not start" in page


def write_summary(tmp_path, text):
    (tmp_path / "summary.json").write_text(text)
    (tmp_path / "telemetry.csv").write_text("time_s,stage\n0,0\n")
    return tmp_path


@pytest.mark.parametrize("text, message", [
    ("{\"verdict\": \"pass\",", "not valid JSON at line 1"),
    ("[1, 2]", "expected a JSON object"),
    ('{"verdict": "maybe"}', "verdict must be one of pass, fail, error"),
    ('{"verdict": "pass", "bounds": {"a": 1}}', "bounds must be a list"),
    ('{"verdict": "pass", "pool": {"x_m": [0]}}', "bad pool or target"),
])
def test_bad_summary_is_a_clear_report_error(tmp_path, text, message):
    with pytest.raises(ReportError, match=message):
        write_report(write_summary(tmp_path, text))


def test_missing_files_are_report_errors(tmp_path):
    with pytest.raises(ReportError, match="not a directory"):
        write_report(tmp_path / "nowhere")
    with pytest.raises(ReportError, match="no summary.json"):
        write_report(tmp_path)
    (tmp_path / "summary.json").write_text('{"verdict": "pass"}')
    with pytest.raises(ReportError, match="no telemetry.csv"):
        write_report(tmp_path)
    (tmp_path / "telemetry.csv").write_text("time_s,stage\n0,1\n0.01,oops\n")
    with pytest.raises(ReportError, match="telemetry.csv"):
        write_report(tmp_path)


def test_text_from_the_run_is_escaped():
    tel = Telemetry.from_arrays(time_s=[0.0, 0.01], stage=[1, 1])
    summary = {"scenario": "<b>x</b>", "verdict": "pass", "bounds": [
        {"name": "a & b", "metric": "m", "value": float("nan"), "limit": 1.0, "comparator": "le", "passed": None}]}
    page = render(summary, tel, {})
    assert "&lt;b&gt;x&lt;/b&gt;" in page and "<b>x</b>" not in page and "a &amp; b" in page
    assert "not evaluated" in page


def test_junit_marks_unevaluated_bounds_skipped():
    suite = build({"scenario": "s", "verdict": "fail", "bounds": [
        {"name": "a", "metric": "m", "value": 1.0, "limit": 2.0, "comparator": "le", "passed": True},
        {"name": "b", "metric": "m", "value": None, "limit": 2.0, "comparator": "le", "passed": None}]}).getroot()[0]
    assert suite.get("skipped") == "1" and suite.get("failures") == "0"
    assert suite.find("testcase[@name='b']/skipped") is not None


def test_plot_options_from_summary_target_and_pool():
    options = plot_options({"scenario": "ball", "pool": {"x_m": [0, 4], "y_m": [0, 2]}, "bounds": [
        {"metric": "release_distance_m", "params": {"target_x_m": 3.0, "target_y_m": 1.5}, "limit": 0.4}]})
    assert options.pool_x_m == (0.0, 4.0) and options.pool_y_m == (0.0, 2.0)
    assert (options.target.x_m, options.target.y_m, options.target.radius_m) == (3.0, 1.5, 0.4)
    assert plot_options({"verdict": "pass"}).target is None


def test_telemetry_without_the_columns_the_plots_need_is_a_report_error(tmp_path):
    with pytest.raises(ReportError, match="no column 'ref_depth_m'"):
        write_report(write_summary(tmp_path, '{"verdict": "pass"}'))


def test_min_max_bound_and_undefined_value_in_junit_and_html():
    bound = {"name": "tries", "metric": "grasp_tries", "value": None, "limit": [1, 6], "comparator": "in",
             "unit": "1", "passed": False}
    summary = {"scenario": "s", "verdict": "fail", "bounds": [bound]}
    failure = build(summary).getroot().find("testsuite/testcase/failure")
    assert failure.get("message") == "grasp_tries = undefined, limit in [1, 6]"
    page = render(summary, Telemetry.from_arrays(time_s=[0.0, 0.01], stage=[1, 1]), {})
    assert "in [1, 6]" in page and '<tr class="failed">' in page


def test_floor_of_the_scenario_reaches_the_plots():
    assert plot_options({"plant": {"floor_depth": 1.8}}).floor_depth_m == 1.8
    assert plot_options({}).floor_depth_m is None


def test_plots_survive_non_finite_samples(tmp_path):
    from bench.report.plots import write_plots
    full = synthetic_telemetry(np.random.default_rng(9), duration_s=20.0)
    columns = {name: np.array(full[name]) for name in full}
    for name in ("depth_m", "x_m", "y_m", "yaw_rad", "thrust1_N"):
        columns[name][-50:] = np.nan                 # the plant diverged at the end
    columns["x_m"][-1] = np.inf
    paths = write_plots(Telemetry(columns), tmp_path)
    assert [p.name for p in paths] == list(PLOT_FILES)
    assert all(png_size(p.read_bytes())[0] > 700 for p in paths)


def test_fault_windows_come_from_the_fault_events_and_are_drawn(tmp_path):
    from bench.report import fault_windows, plot_options
    summary = {"verdict": "fail", "sim_time_s": 16.0, "events": [
        {"time_s": 2.0, "kind": "fault_start", "detail": "esc_dead (index=2) from 2 s for 3 s"},
        {"time_s": 3.0, "kind": "grasp", "detail": "try 1"},
        {"time_s": 5.0, "kind": "fault_end", "detail": "esc_dead (index=2) from 2 s for 3 s"},
        {"time_s": 9.0, "kind": "fault_start", "detail": "sensor_bias (sensor=depth, bias=0.3) from 9 s"}]}
    windows = fault_windows(summary)
    assert [(w.start_s, w.end_s, w.label) for w in windows] == [
        (2.0, 5.0, "esc_dead (index=2)"), (9.0, 16.0, "sensor_bias (sensor=depth, bias=0.3)")]
    from bench.report.plots import errors_plot
    figure = errors_plot(synthetic_telemetry(np.random.default_rng(1), duration_s=20.0), plot_options(summary))
    hatched = [p for ax in figure.axes for p in ax.patches if p.get_hatch() == "///"]
    assert len(hatched) == 2 * len(figure.axes)       # both windows on every axis


def test_yaw_and_command_axes_follow_the_data():
    """A yaw step of 0.6 rad and commands of +-1000 fill their axes instead of +-pi and +-8191."""
    from bench.report.plots import PlotOptions, attitude_plot, thrusters_plot
    tm = synthetic_telemetry(np.random.default_rng(2), duration_s=20.0)
    columns = {name: np.array(tm[name]) for name in tm.names}
    columns["ref_yaw_rad"] = np.where(columns["time_s"] > 10.0, 0.6, 0.0)
    columns["yaw_rad"] = columns["ref_yaw_rad"] * 0.98
    for i in range(1, 5):
        columns[f"cmd{i}"] = 1000.0 * np.sin(columns["time_s"] + i)
    tm = Telemetry(columns)
    low, high = attitude_plot(tm, PlotOptions()).axes[2].get_ylim()
    assert low < 0.0 and 0.6 < high and high - low < 1.0
    low, high = thrusters_plot(tm, PlotOptions()).axes[0].get_ylim()
    assert -1300 < low < -1000 and 1000 < high < 1300
