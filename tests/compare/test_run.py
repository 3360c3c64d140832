"""bench compare: the bench beside a log (median and range over seeds, ratio, the band, the verdict), the
per-stage RMS, compare.json from a real log and real runs."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bench import api
from bench.cli import main
from bench.compare import AXES, BAND, stage_rmse
from bench.compare.run import median_run, side_by_side, summarise_runs
from bench.recorded import read_log
from bench.metrics import evaluate
from bench.telemetry import Telemetry


def run(rid, verdict, **rmse):
    overall = {a: rmse.get(a, 0.1) for a in AXES}
    return {"id": rid, "seed": int(rid[-1]), "verdict": verdict,
            "rmse": {"overall": overall, "stages": {str(s): dict(overall) for s in (1, 2, 3, 4)}}}


def test_the_bench_side_is_the_median_and_range_over_seeds_and_the_pass_rate():
    runs = [run("r1", "pass", roll_rad=0.04), run("r2", "fail", roll_rad=0.06), run("r3", "pass", roll_rad=0.05),
            {"id": "r4", "seed": 4, "verdict": "error", "rmse": None}]
    bench = summarise_runs(runs)
    assert bench["rmse_median"]["roll_rad"] == pytest.approx(0.05)
    assert bench["rmse_range"]["roll_rad"] == pytest.approx([0.04, 0.06])
    assert bench["pass_rate"] == 0.5                      # the run in error counts, as not passing
    assert bench["verdict"] == "pass"                     # half or more passed
    assert bench["median_run"] == "r3"


def test_the_median_run_is_nearest_the_median_on_every_axis():
    runs = [run("r1", "pass", depth_m=0.05, roll_rad=0.10), run("r2", "pass", depth_m=0.06, roll_rad=0.05),
            run("r3", "pass", depth_m=0.065, roll_rad=0.06)]
    assert median_run(runs, {**{a: 0.1 for a in AXES}, "depth_m": 0.06, "roll_rad": 0.06}) == "r3"


def test_ratio_band_and_verdict():
    log = {"rmse": {"depth_m": 0.05, "pitch_rad": 0.01, "roll_rad": 0.1, "yaw_rad": 0.0}, "verdict": "fail"}
    bench = {"rmse_median": {"depth_m": 0.05 * BAND[1] + 1e-4, "pitch_rad": 0.01 * BAND[0], "roll_rad": 0.05,
                             "yaw_rad": 0.3}, "verdict": "pass"}
    doc = side_by_side(log, bench)
    assert doc["ratio"]["roll_rad"] == pytest.approx(0.5) and math.isnan(doc["ratio"]["yaw_rad"])
    assert doc["within_band"] == {"depth_m": False, "pitch_rad": True, "roll_rad": False, "yaw_rad": False}
    assert doc["verdict_predicted"] is False and doc["band"] == list(BAND)


def test_stage_rmse_counts_each_stage_alone_and_the_bounds_window_overall():
    t = np.round(np.arange(0.0, 40.0, 0.01), 3)
    stage = np.where(t < 10, 1, np.where(t < 20, 2, np.where(t < 30, 3, 4)))
    roll = np.where(stage == 2, 0.1, 0.0)                     # roll off by 0.1 rad in stage 2 only
    zeros = np.zeros_like(t)
    telemetry = Telemetry.from_arrays(time_s=t, stage=stage, sensor_depth_m=zeros, ref_depth_m=zeros,
                                      ahrs_roll_rad=roll, ahrs_pitch_rad=zeros, ahrs_yaw_rad=zeros,
                                      ref_roll_rad=zeros, ref_pitch_rad=zeros, ref_yaw_rad=zeros,
                                      payload_attached=zeros)
    s = api.load("ball", {"plant.sensor_x": 0.0, "plant.sensor_y": 0.0, "plant.sensor_z": 0.0})
    rmse = stage_rmse(telemetry, s)
    assert rmse["stages"]["2"]["roll_rad"] == pytest.approx(0.1)
    assert rmse["stages"]["3"]["roll_rad"] == 0.0
    assert rmse["overall"]["roll_rad"] == pytest.approx(0.05)       # a quarter of the samples off by 0.1


@pytest.mark.e2e
@pytest.mark.timeout(1200)
def test_compare_json_of_a_shipped_plant_log_predicts_it(tmp_path, fmu_path, capsys):
    """A log of the shipped plant (seed 9), compared with the shipped plant over seeds 1-3: compare.json holds
    the log's RMS as the run measured them (within 1 %), each bench run's as its summary.json, and the bench
    predicts the log: depth, pitch and roll within the band, the verdict the log's.  Not yaw: its error is
    the tether's random twist ([pool.tether], 0.3 N m over 30 s), which seeds do not share (docs/replay.md)."""
    made = api.run(api.load("ball", {"scenario.duration_s": 120.0, "scenario.seed": 9}), tmp_path / "log",
                   fmu=fmu_path, report=False)
    out = tmp_path / "compare"
    status = main(["compare", str(made.out_dir / "bus.log"), "--scenario", "ball", "--seeds", "3", "--out", str(out),
                   "--workers", "2", "--fmu", str(fmu_path), "-q"])
    printed = capsys.readouterr().out
    doc = json.loads((out / "compare.json").read_text())
    assert set(doc) >= {"log", "bench", "ratio", "within_band", "band", "verdict_predicted"}
    by_metric = {b["metric"]: b["value"] for b in made.summary["bounds"]}
    for axis in AXES:                                                   # the log judged as the run judged itself
        assert doc["log"]["rmse"][axis] == pytest.approx(by_metric[f"rmse_{axis}"], rel=0.01), axis
    assert doc["log"]["verdict"] == ("pass" if all(b["passed"] for b in made.summary["bounds"]
                                                   if b["metric"].startswith("rmse_")) else "fail")
    bench = doc["bench"]
    assert [r["seed"] for r in bench["runs"]] == [1, 2, 3] == bench["seeds"]
    assert doc["log"]["window_end_s"] == {axis: None for axis in AXES}       # 120 s: nothing released yet
    for r in bench["runs"]:
        summary = json.loads((out / r["dir"] / "summary.json").read_text())
        values = {b["metric"]: b["value"] for b in summary["bounds"]}
        assert r["run_verdict"] == summary["verdict"]
        for axis in AXES:                                               # the same window: the run's RMS bounds
            assert r["rmse"]["overall"][axis] == pytest.approx(values[f"rmse_{axis}"], rel=1e-9)
        rms_bounds = [b for b in summary["bounds"] if b["metric"].startswith("rmse_")]
        assert r["verdict"] == ("pass" if all(b["passed"] for b in rms_bounds) else "fail")
    for axis in AXES:
        values = [r["rmse"]["overall"][axis] for r in bench["runs"]]
        assert bench["rmse_median"][axis] == pytest.approx(float(np.median(values)))
        assert bench["rmse_range"][axis] == pytest.approx([min(values), max(values)])
        assert doc["ratio"][axis] == pytest.approx(bench["rmse_median"][axis] / doc["log"]["rmse"][axis])
    assert bench["pass_rate"] == sum(r["verdict"] == "pass" for r in bench["runs"]) / 3
    assert doc["compared_bounds"] == ["depth RMS error", "pitch RMS error", "roll RMS error", "yaw RMS error"]
    assert (out / "compare.png").stat().st_size > 10_000 and "roll_rad" in (out / "report.html").read_text()
    assert "roll_rad" in printed and "compare.json" in printed
    # self-consistency: the shipped plant predicts a log of the shipped plant
    assert all(doc["within_band"][axis] for axis in ("depth_m", "pitch_rad", "roll_rad")), doc["ratio"]
    assert doc["verdict_predicted"]
    assert status == (0 if all(doc["within_band"].values()) else 1)
    telemetry = read_log(made.out_dir / "bus.log", carry_depths=4).telemetry
    assert doc["log"]["rmse_stages"]["1"]["roll_rad"] == pytest.approx(
        evaluate(telemetry, "rmse_roll_rad", signal="sensed", stages=[1], until_release_plus_s=20.0))


@pytest.mark.parametrize("setup, args, message", [
    (lambda d: None, ["--seeds", "0"], "--seeds 0: expected a number of seeds >= 1"),
    (lambda d: (d / "empty.log").write_text(""), [], "empty.log: empty file"),
    (lambda d: (d / "bad.toml").write_text("[plant]\nK_f = -1.0\n"), ["--set-file", "{d}/bad.toml"],
     "bad.toml: plant.K_f: expected a number > 0"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, setup, args, message):
    setup(tmp_path)
    (tmp_path / "empty.log").touch()
    out = tmp_path / "out"
    argv = ["compare", str(tmp_path / "empty.log"), "--scenario", "ball", "--out", str(out), "-q"]
    assert main(argv + [a.format(d=tmp_path) for a in args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
