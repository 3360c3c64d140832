"""The zoomable panels of report.html: embedded data and script, nothing external, min/max decimation."""
from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from bench.report import interactive
from bench.report.html import render
from bench.report.interactive import declared_columns, minmax_decimate, payload, quantum, section
from bench.report.plots import PlotOptions, sensed_depth
from bench.report.synthetic import synthetic_telemetry
from bench.telemetry.table import Telemetry
from support.paths import TESTS

HARNESS = (TESTS / "support") / "tsplot_harness.js"
DATA = re.compile(r'<script type="application/json" id="tsplot-data">(.*?)</script>', re.S)


@pytest.fixture(scope="module")
def telemetry() -> Telemetry:
    return synthetic_telemetry(np.random.default_rng(3), duration_s=40.0)


def summary_with_fault() -> dict:
    return {"verdict": "pass", "scenario": "synthetic", "sim_time_s": 40.0, "events": [
        {"time_s": 10.0, "kind": "fault_start", "detail": "esc_dead (index=1) from 10 s for 5 s"},
        {"time_s": 15.0, "kind": "fault_end", "detail": "esc_dead (index=1) from 10 s for 5 s"}]}


def embedded(page: str) -> dict:
    (text,) = DATA.findall(page)
    return json.loads(text)


def test_the_page_embeds_the_data_and_the_script_and_references_nothing_external(telemetry):
    page = render(summary_with_fault(), telemetry, {})
    assert len(DATA.findall(page)) == 1
    assert interactive.script().strip() in page
    assert '<div id="tsplot"></div>' in page
    assert "http://" not in page and "https://" not in page
    assert not re.search(r"""<script[^>]*\bsrc\s*=""", page)
    assert not re.search(r"""\b(src|href)\s*=\s*["']?\s*(https?:)?//""", page)
    assert "<link" not in page and "@import" not in page


def test_the_embedded_json_parses_and_has_the_declared_columns(telemetry):
    document = embedded(render(summary_with_fault(), telemetry, {}))
    columns = [s["column"] for p in document["panels"] for s in p["series"]]
    assert columns == [c for c in declared_columns() if c in telemetry or c == interactive.SENSED_DEPTH]
    assert {"depth_m", "ref_depth_m", "roll_rad", "ref_yaw_rad", "cmd1", "cmd4", "rpm2", "gripper_pos"} <= set(columns)
    t = np.array(document["t"]) * document["time_quantum_s"]
    assert len(telemetry) <= interactive.MAX_POINTS and document["bucket_samples"] == 1
    np.testing.assert_allclose(t, telemetry.time_s, atol=document["time_quantum_s"] / 2)
    for p in document["panels"]:
        for s in p["series"]:
            values = np.array([np.nan if v is None else v for v in s["v"]], dtype=float) * s["quantum"]
            assert len(values) == len(t)
            expected = (sensed_depth(telemetry, PlotOptions()) if s["column"] == interactive.SENSED_DEPTH
                        else telemetry[s["column"]])
            np.testing.assert_allclose(values, expected, atol=s["quantum"] / 2 + 1e-12)
    assert [f["label"] for f in document["faults"]] == ["esc_dead (index=1)"]
    assert (document["faults"][0]["start_s"], document["faults"][0]["end_s"]) == (10.0, 15.0)
    assert [s["stage"] for s in document["stages"]] == [s.stage for s in telemetry.stages()]
    kinds = {e["kind"] for e in document["events"]}
    assert {"grasp", "release", "try"} <= kinds and "stage" not in kinds


def test_decimation_keeps_the_minimum_and_maximum_of_a_spiky_series():
    rng = np.random.default_rng(11)
    n = 48_001                                    # 480 s at 100 Hz
    t = np.arange(n) * 0.01
    v = rng.normal(0.0, 0.01, n)
    spikes = {12_345: 5.0, 30_001: -4.0, n - 1: 3.0}     # one sample each, the last one in a short bucket
    for k, value in spikes.items():
        v[k] = value
    td, cols = minmax_decimate(t, {"x": v, "flat": np.ones(n)}, max_points=1000)
    d = cols["x"]
    assert len(td) == len(d) <= 1000 and np.all(np.diff(td) >= 0)
    assert d.max() == 5.0 and d.min() == -4.0 and 3.0 in d
    assert np.all(cols["flat"] == 1.0)
    size = interactive.bucket_size(n, 1000)
    for b in range(len(d) // 2):                  # every bucket: its extremes, in the order they came
        chunk = v[b * size:(b + 1) * size]
        first, second = sorted([int(np.argmin(chunk)), int(np.argmax(chunk))])
        assert (d[2 * b], d[2 * b + 1]) == (chunk[first], chunk[second])
        assert (td[2 * b], td[2 * b + 1]) == (t[b * size], t[min((b + 1) * size, n) - 1])


def test_decimation_ignores_non_finite_samples_and_a_bucket_of_none_is_a_gap():
    t = np.arange(100) * 0.01
    v = np.linspace(0.0, 1.0, 100)
    v[3] = np.nan
    v[50:] = np.inf
    _, cols = minmax_decimate(t, {"v": v}, max_points=20)           # 10 buckets of 10
    d = cols["v"]
    assert d[0] == v[0] and d[1] == v[9]
    assert np.isnan(d[10:]).all() and np.isfinite(d[:10]).all()
    assert interactive._quantise(d[8:12], 1e-4)[2:] == [None, None]


def test_a_short_recording_is_embedded_whole_and_max_points_is_checked():
    t = np.arange(10) * 0.01
    td, cols = minmax_decimate(t, {"v": t * 2}, max_points=10)
    np.testing.assert_array_equal(td, t) and np.testing.assert_array_equal(cols["v"], t * 2)
    with pytest.raises(ValueError, match="max_points"):
        minmax_decimate(t, {"v": t}, max_points=1)


def test_text_from_the_run_cannot_end_the_script_element(telemetry):
    summary = summary_with_fault()
    for e in summary["events"]:
        e["detail"] = "</script><script>alert(1)</script> & more from 10 s"
    page = render(summary, telemetry, {})
    document = embedded(page)                      # the first </script> after the data is the real one
    assert document["faults"][0]["label"] == "</script><script>alert(1)</script> & more"
    assert "alert(1)</script>" not in page


def test_a_480_s_run_embeds_under_a_megabyte_and_keeps_the_declared_resolution():
    tm = synthetic_telemetry(np.random.default_rng(5), duration_s=480.0)
    html = section({"verdict": "pass", "sim_time_s": 480.0}, tm)
    document = json.loads(DATA.search(html).group(1))
    assert len(tm) > 40_000 and len(document["t"]) <= interactive.MAX_POINTS
    assert len(html.encode()) < 1_000_000
    depth = next(s for p in document["panels"] for s in p["series"] if s["column"] == "depth_m")
    assert depth["quantum"] == quantum("depth_m") == 1e-4
    assert max(depth["v"]) * depth["quantum"] == pytest.approx(np.max(tm.depth_m), abs=1e-4)


def test_no_samples_no_panels():
    empty = Telemetry({"time_s": np.empty(0), "depth_m": np.empty(0)})
    assert section({"verdict": "error"}, empty) == ""
    assert payload({"verdict": "error"}, Telemetry({"time_s": [0.0], "depth_m": [1.0]}))["t"] == [0]


@pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed: the plotter is not executed")
def test_the_plotter_draws_every_panel_zooms_all_of_them_and_resets(telemetry, tmp_path):
    """tsplot.js under node with a fake canvas: panels drawn, hover read-out, drag zoom, double-click reset."""
    document = payload(summary_with_fault(), telemetry)
    (tmp_path / "data.json").write_text(json.dumps(document))
    (tmp_path / "script.js").write_text(interactive.script())
    width, left, right = 1000, 62, 14                 # the harness's panel width, tsplot.js's PAD.l and PAD.r
    x_of = lambda time_s: left + time_s / telemetry.time_s[-1] * (width - left - right)    # noqa: E731
    actions = [{"hover": x_of(20.0)}, {"drag": [x_of(10.0), x_of(12.0)]}, {"hover": left}, {"dblclick": True},
               {"hover": left}]
    (tmp_path / "actions.json").write_text(json.dumps(actions))
    out = subprocess.run(["node", str(HARNESS), *(str(tmp_path / f) for f in ("data.json", "script.js",
                                                                                 "actions.json"))],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    hover, zoomed, hover_zoomed, reset, hover_reset = (json.loads(line) for line in out.stdout.splitlines())
    panels = len(document["panels"])
    assert len(hover["lines"]) == panels == 8
    assert all(n > len(document["t"]) for n in hover["lines"])          # every series drawn over the whole run
    times = [float(re.match(r"t = ([-\d.]+) s", r).group(1)) for r in hover["read"]]
    assert times == [pytest.approx(20.0, abs=0.02)] * panels            # one cursor over every panel
    depth = telemetry.depth_m[int(np.argmin(np.abs(telemetry.time_s - times[0])))]
    assert f"true depth {depth:.4f} m" in hover["read"][0]
    assert all(z < n / 10 for z, n in zip(zoomed["lines"], hover["lines"]))   # 2 s of 40 s drawn, on every panel
    assert hover_zoomed["read"][3].startswith("t = 10.0")               # the left edge is now 10 s (yaw panel)
    assert reset["lines"] == hover["lines"] and hover_reset["read"][0].startswith("t = 0.000 s")
