"""bench judge: a log the bench recorded itself is judged as its run was, on the sensed signals."""
from __future__ import annotations

import json

import pytest
from support.recorded import QUICK, remap, rewrite, set_options

from bench.cli import main

RMS_BOUNDS = ("depth RMS error", "pitch RMS error", "roll RMS error", "yaw RMS error")


@pytest.fixture(scope="module")
def judged(quick_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("judged") / "ball"
    status = main(["judge", str(quick_run.out_dir / "bus.log"), "--scenario", "ball", "--out", str(out),
                   *set_options(QUICK)])
    return status, out, json.loads((out / "summary.json").read_text())


def test_judge_equals_run(quick_run, judged):
    status, out, summary = judged
    run = quick_run.summary
    assert summary["metrics"]["signals"]["rmse"] == "sensed"
    for axis, value in run["metrics"]["rmse_sensed"].items():
        assert summary["metrics"]["rmse"][axis] == pytest.approx(value, rel=0.01), axis
    theirs = {b["name"]: b for b in run["bounds"]}
    for bound in summary["bounds"]:
        if bound["judgeable"]:
            assert bound["passed"] == theirs[bound["name"]]["passed"], bound["name"]
        if bound["name"] in RMS_BOUNDS:
            assert bound["value"] == pytest.approx(theirs[bound["name"]]["value"], rel=0.01), bound["name"]
    verdict = "pass" if all(b["passed"] for b in summary["bounds"] if b["judgeable"]) else "fail"
    assert summary["verdict"] == verdict and status == {"pass": 0, "fail": 1}[verdict]


def test_bounds_a_log_cannot_judge_say_so_and_are_not_passed(judged, capsys):
    status, out, summary = judged
    skipped = {b["name"]: b for b in summary["bounds"] if not b["judgeable"]}
    assert skipped["released elsewhere"]["needs"] == "object_x_m"                # where the object lies
    assert skipped["depth overshoot on reference changes"]["needs"] == "depth_m"  # the true depth
    assert all(b["passed"] is None and b["value"] is None for b in skipped.values())
    assert {b["name"] for b in summary["bounds"] if b["judgeable"]} >= {*RMS_BOUNDS, "grasp within the allowed tries"}


def test_the_folder_holds_the_runs_files(quick_run, judged):
    status, out, summary = judged
    files = {p.name for p in out.iterdir()}
    assert {"summary.json", "telemetry.csv", "report.html", "junit.xml", "depth.png", "attitude.png",
            "errors.png"} <= files and "path.png" not in files          # no position in a log
    assert set(summary["files"]) == files
    assert summary["source_log"] == str(quick_run.out_dir / "bus.log")
    assert [s["stage"] for s in summary["stages"]] == [1, 2, 3, 4]
    assert summary["counters"]["log"]["frames"] > 0 and summary["counters"]["log"]["lost_frames"] == 0
    assert summary["grasp_tries"] == quick_run.summary["grasp_tries"]
    assert "not judgeable from a log: its metric needs the column object_x_m" in (out / "report.html").read_text()


def test_the_table_is_printed(quick_run, tmp_path, capsys):
    status = main(["judge", str(quick_run.out_dir / "bus.log"), "--scenario", "ball", "--out", str(tmp_path / "j"),
                   *set_options(QUICK)])
    text = capsys.readouterr().out
    assert status in (0, 1)
    assert "depth RMS error" in text and "not judgeable from a log (needs object_x_m)" in text
    assert "verdict: " in text and "RMS errors on the sensed signals" in text


def test_a_bus_with_other_node_ids_is_judged_with_nodes(quick_run, judged, tmp_path):
    moved = rewrite(quick_run.out_dir / "bus.log", tmp_path / "pool.log", remap({10: 12, 40: 44, 41: 45, 50: 52}))
    nodes = tmp_path / "nodes.toml"
    nodes.write_text("controller = 12\nahrs = 44\ndepth = 45\npilot = 52\n")
    out = tmp_path / "judged"
    status = main(["judge", str(moved), "--scenario", "ball", "--nodes", str(nodes), "--out", str(out),
                   *set_options(QUICK)])
    summary = json.loads((out / "summary.json").read_text())
    assert status == judged[0] and summary["nodes"]["ahrs"] == 44
    assert summary["metrics"]["rmse"] == judged[2]["metrics"]["rmse"]
