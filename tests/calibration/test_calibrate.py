"""The calibration's measurements and tables (bench/calibration), on synthetic recordings."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bench.calibrate import behaviours as bh
from bench.calibration import paper
from bench.calibrate.run import tables
from bench.telemetry.table import Telemetry

H = 0.01


def _recording(n: int, **columns) -> Telemetry:
    t = np.arange(n) * H
    base = dict(time_s=t, stage=np.full(n, 3.0), ref_depth_m=np.full(n, 1.0), sensor_depth_m=np.full(n, 1.0),
                ahrs_roll_rad=np.zeros(n), ref_roll_rad=np.zeros(n), ahrs_pitch_rad=np.zeros(n),
                ahrs_yaw_rad=np.zeros(n), ref_yaw_rad=np.zeros(n), payload_attached=np.zeros(n),
                saturation=np.zeros(n))
    base.update(columns)
    return Telemetry.from_arrays(**base)


def test_the_oscillation_at_constant_reference_is_the_peak_to_peak_after_settling():
    n = 6000                                        # 60 s at one reference
    t = np.arange(n) * H
    z = 1.0 + 0.04 * np.sin(2 * np.pi * t / 8.0)   # 8 cm peak to peak
    z[:500] += 0.5                                  # a transient in the first 5 s: inside the settling time
    value = bh.depth_oscillation_m(_recording(n, sensor_depth_m=z), {})
    assert value == pytest.approx(0.08, rel=0.02)


def test_no_constant_reference_long_enough_gives_nan():
    n = 3000
    ref = np.where(np.arange(n) % 1500 < 750, 1.0, 1.5)     # changes every 7.5 s
    assert math.isnan(bh.depth_oscillation_m(_recording(n, ref_depth_m=ref), {}))


def test_the_roll_offset_counts_only_the_samples_with_the_object_held():
    n = 1000
    held = (np.arange(n) >= 500).astype(float)
    roll = np.where(held > 0, -0.03, 0.02)
    value = bh.roll_offset_held_rad(_recording(n, ahrs_roll_rad=roll, payload_attached=held), {})
    assert value == pytest.approx(-0.03)
    assert math.isnan(bh.roll_offset_held_rad(_recording(n), {}))


def test_the_pitch_noise_is_what_a_one_second_mean_does_not_explain():
    n = 20000
    rng = np.random.default_rng(3)
    slow = 0.2 * np.sin(2 * np.pi * np.arange(n) * H / 60.0)       # a slow manoeuvre is not noise
    noise = rng.normal(0.0, 0.02, n)
    value = bh.pitch_noise_rad(_recording(n, ahrs_pitch_rad=slow + noise), {})
    assert 3.0 * 0.02 < value < 3.6 * 0.02              # 99.9th percentile of |N(0, s)| is 3.29 s
    assert bh.pitch_noise_rad(_recording(n, ahrs_pitch_rad=slow), {}) < 0.001


@pytest.mark.parametrize("rows", [0, 1])
def test_a_run_that_ended_at_its_start_measures_nan_not_an_error(rows):
    """A run whose controller never started records at most one row: every behaviour gives a number or
    nan, none raises (a calibration of such runs printed nothing but a traceback: the pitch noise divided
    by the nan spacing of one row), and those that need a time series are nan."""
    recording = _recording(rows)
    values = {b.name: b.measure(recording, {}) for b in bh.BEHAVIOURS}
    assert all(isinstance(v, float) for v in values.values())
    for name in ("pitch noise magnitude", "depth oscillation at constant reference (peak to peak)",
                 "yaw / reference correlation", "depth overshoot on ~0.5 m changes"):
        assert math.isnan(values[name]), name


def test_the_overshoot_is_the_median_of_the_half_metre_steps():
    steps = [{"size": 0.5, "overshoot_pct": 10.0}, {"size": -0.45, "overshoot_pct": 30.0},
             {"size": 0.5, "overshoot_pct": 20.0}, {"size": 1.2, "overshoot_pct": 90.0}]
    assert bh.depth_overshoot_pct(_recording(10), {"metrics": {"depth_steps": steps}}) == 20.0
    assert math.isnan(bh.depth_overshoot_pct(_recording(10), {"metrics": {"depth_steps": []}}))


def test_the_yaw_correlation_is_low_when_the_yaw_ignores_its_reference():
    n = 10000
    t = np.arange(n) * H
    ref = np.where(t > 50, 0.6, 0.0)
    follows = _recording(n, ref_yaw_rad=ref, ahrs_yaw_rad=ref + 0.01 * np.sin(t))
    ignores = _recording(n, ref_yaw_rad=ref, ahrs_yaw_rad=0.4 * np.sin(2 * np.pi * t / 37.0))
    assert bh.yaw_reference_correlation(follows, {}) > 0.9
    assert abs(bh.yaw_reference_correlation(ignores, {})) < 0.5


def test_take_off_saturation_is_the_fraction_of_stage_three():
    n = 1000
    stage = np.where(np.arange(n) < 500, 2.0, 3.0)
    sat = np.where(np.arange(n) >= 900, 1.0, 0.0)
    assert bh.takeoff_saturation(_recording(n, stage=stage, saturation=sat), {}) == pytest.approx(0.2)


def test_the_grasp_time_is_judged_against_each_object_s_time_in_the_paper():
    timing = next(b for b in bh.BEHAVIOURS if b.measure is bh.grasp_time_s)
    assert timing.judge({"ball": 132.0, "bottle": 548.0, "plant": 573.0})
    assert not timing.judge({"ball": 60.0, "bottle": 548.0, "plant": 573.0})     # 6.1.1: no ball before 120 s
    assert not timing.judge({"ball": 132.0, "bottle": 358.0, "plant": 573.0})
    assert not timing.judge({"ball": 132.0, "bottle": 548.0})                     # a plant never grasped


def _collected(scale: dict[str, float]) -> dict:
    values = {}
    for obj in paper.OBJECTS:
        cells = {axis: [scale.get(obj, 1.0) * paper.RMS[obj][axis].value] * 5 for axis in paper.AXES}
        cells.update({b.name: [math.nan] * 5 for b in bh.BEHAVIOURS})
        values[obj] = cells
    return {"values": values, "passed": {o: [True] * 5 for o in paper.OBJECTS}}


def test_the_cells_are_judged_on_the_band_and_the_ranking_on_the_medians():
    t = tables(_collected({"plant": 1.5}))
    assert [c["in_band"] for c in t["cells"] if c["object"] != "plant"] == [True] * 8
    assert not any(c["in_band"] for c in t["cells"] if c["object"] == "plant")
    assert t["ranking"] == {"depth": True, "pitch": True}
    assert not any(b["present"] for b in t["behaviours"])          # nan everywhere is never "present"
    swapped = tables(_collected({"ball": 5.0}))                      # the ball worse than the bottle
    assert swapped["ranking"] == {"depth": False, "pitch": False}


def test_the_paper_table_is_section_six():
    assert paper.RMS["ball"]["depth"].value == 0.0432 and paper.RMS["plant"]["yaw"].value == 0.5164
    assert paper.bound_limit("ball", "depth") == round(1.3 * 0.0432, 4)


def test_bench_calibrate_runs_the_seeds_as_a_sweep_and_reads_its_cells_from_the_recorded_bounds(tmp_path):
    import json

    from bench.calibrate.run import CalibrationOptions, calibrate
    from bench.sweep.runner import SweepOptions

    out = tmp_path / "cal"
    status, folder, text = calibrate(CalibrationOptions(
        seeds=2, objects=("ball",), fixed={"scenario.duration_s": 20.0},
        sweep=SweepOptions(out_dir=out, workers=2, progress=False)))
    assert folder == out and (out / "calibration.md").read_text() == text
    assert status == 1                       # 20 s of the ball is not the paper's test
    doc = json.loads((out / "sweep.json").read_text())
    assert sorted(r["seed"] for r in doc["runs"]) == [1, 2]
    depth = [json.loads((out / r["dir"] / "summary.json").read_text()) for r in doc["runs"]]
    recorded = sorted(next(b["value"] for b in s["bounds"] if b["metric"] == "rmse_depth_m") for s in depth)
    cell = next(c for c in json.loads((out / "calibration.json").read_text())["cells"] if c["axis"] == "depth")
    assert cell["median"] == pytest.approx(float(np.median(recorded)))
    assert cell["p10"] <= cell["median"] <= cell["p90"]
    assert "--set scenario.duration_s=20.0" in text and "| ball | depth | 0.0432 m |" in text


def test_a_sweep_reads_a_metric_as_the_run_s_bound_computed_it():
    from bench.sweep.results import flat_metrics

    summary = {"metrics": {"rmse": {"depth_m": 0.03}, "rmse_sensed": {"depth_m": 0.05}, "grasp_tries": 2},
               "bounds": [{"metric": "rmse_depth_m", "value": 0.06}]}     # e.g. signal = "sensed", a window
    flat = flat_metrics(summary)
    assert flat["rmse_depth_m"] == 0.06 and flat["rmse_sensed_depth_m"] == 0.05 and flat["grasp_tries"] == 2


@pytest.mark.parametrize("obj", paper.OBJECTS)
def test_the_procedures_rms_bounds_are_the_top_of_the_band_on_the_sensed_signals(obj):
    from bench.scenario.loader import load
    from bench.scenario.resolve import resolve_scenario

    bounds = {b.metric: b for b in load(resolve_scenario(obj)).bounds}
    for axis, metric in paper.METRIC.items():
        assert bounds[metric].max == paper.bound_limit(obj, axis)
        assert bounds[metric].params["signal"] == "sensed"


def _recorded(folder: Path, obj: str, seeds: range, depth_m: float, limit_m: float = 0.0562) -> Path:
    """A calibration folder as bench calibrate leaves it: sweep.json with each run's recorded bounds (the
    run folders without telemetry: their behaviours are not measured)."""
    import json

    folder.mkdir(parents=True)
    runs = [{"scenario": obj, "seed": s, "verdict": "pass" if s % 2 else "fail", "dir": f"runs/{obj}-{s:04d}",
             "bounds": [{"metric": paper.METRIC["depth"], "value": depth_m + 0.001 * s, "limit": limit_m}]}
            for s in seeds]
    (folder / "sweep.json").write_text(json.dumps({"runs": runs}))
    return folder


def test_recorded_calibrations_are_joined_seed_by_seed_and_judged_anew(tmp_path):
    from bench.calibrate.run import join, recorded

    a = _recorded(tmp_path / "a", "ball", range(1, 6), 0.040)
    b = _recorded(tmp_path / "b", "ball", range(6, 11), 0.040)
    joined = join([a, b])
    assert sorted(joined["seeds"]["ball"]) == list(range(1, 11))
    assert joined["passed"]["ball"].count(True) == 5
    cell = next(c for c in tables(joined)["cells"] if c["axis"] == "depth")
    assert cell["median"] == pytest.approx(0.040 + 0.001 * 5.5)      # the ten runs' median, not one folder's
    assert cell["bound"] == 0.0562 and cell["bound_over_median"] == pytest.approx(0.0562 / 0.0455)
    status, text = recorded([a, b])
    assert status == 1                                               # nine cells missing: not the target
    assert "| ball | depth | 0.0432 m | 0.0455 m |" in text and "| 0.0562 | 1.24 |" in text
    assert "ball 5/10" in text and f"`{a}`, `{b}`" in text


def test_joining_a_seed_twice_or_a_folder_without_a_sweep_is_refused(tmp_path):
    from bench.calibrate.run import join
    from bench.errors import BadInput

    a = _recorded(tmp_path / "a", "ball", range(1, 6), 0.040)
    again = _recorded(tmp_path / "again", "ball", range(5, 8), 0.040)
    with pytest.raises(BadInput, match=r"again: ball seed 5 is also in .*a"):
        join([a, again])
    (tmp_path / "empty").mkdir()
    with pytest.raises(BadInput, match=r"empty: no sweep.json"):
        join([a, tmp_path / "empty"])
    plant = _recorded(tmp_path / "plant", "plant", range(1, 6), 0.03, limit_m=0.2044)
    assert set(join([a, plant])["values"]) == {"ball", "plant"}     # objects of different folders side by side


def test_bench_calibrate_tables_prints_recorded_folders_and_names_a_bad_one(tmp_path, capsys):
    from bench.cli import main

    a = _recorded(tmp_path / "a", "ball", range(1, 4), 0.040)
    assert main(["calibrate", "--tables", str(a)]) == 1             # judged: not the target, ran nothing
    out = capsys.readouterr().out
    assert "| ball | depth | 0.0432 m | 0.042 m |" in out and not (a / "calibration.md").exists()
    assert main(["calibrate", "--tables", str(a), str(tmp_path / "none")]) == 2
    assert f"{tmp_path / 'none'}: no sweep.json" in capsys.readouterr().err


def test_a_calibration_can_start_at_a_later_seed_to_be_joined_with_a_first_one():
    from bench.calibrate.run import CalibrationOptions, calibration_sweep

    assert calibration_sweep(CalibrationOptions(seeds=3)).seeds == (1, 2, 3)
    later = calibration_sweep(CalibrationOptions(seeds=3, first_seed=11, objects=("ball",)))
    assert later.seeds == (11, 12, 13) and "seeds 11-13" in later.header.description
