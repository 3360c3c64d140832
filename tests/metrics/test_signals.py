"""Tracking metrics on the true or the sensed signal, over a window of stages and up to the release.

Synthetic telemetry with known answers; the bound parameters (``signal``, ``stages``,
``until_release_plus_s``) checked when a scenario loads, and said by the bound's text.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.cosim.verdict import evaluate_bounds
from bench.params import load as load_parameters
from bench.metrics import evaluate, metric_reference, parameters, sensed_depth_m, summary_metrics
from bench.telemetry.columns import NAMES as COLUMNS
from bench.telemetry.table import Telemetry
from bench.scenario.loader import key_reference, load
from bench.scenario.resolve import resolve_scenario
from bench.scenario.schema import ScenarioError

DT = 0.01
PLANT = load_parameters().values("plant")
TRACKING = ("rmse_depth_m", "rmse_roll_rad", "rmse_pitch_rad", "rmse_yaw_rad", "max_abs_depth_error_m",
            "max_overshoot_pct", "max_settling_time_s")


def telemetry(n: int, **columns) -> Telemetry:
    """n samples at 10 ms in stage 1 (unless given), everything else zero, the payload never held."""
    names = ("depth_m", "roll_rad", "pitch_rad", "yaw_rad", "sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad",
             "ahrs_yaw_rad", "ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad", "payload_attached")
    base = {"time_s": np.arange(n) * DT, "stage": np.ones(n), **{name: np.zeros(n) for name in names}}
    base.update(columns)
    return Telemetry(base)


def port_depth(depth, roll, pitch, port=(PLANT["sensor_x"], PLANT["sensor_y"], PLANT["sensor_z"])):
    """The depth of the port of a body origin at ``depth`` with attitude roll, pitch, by (1)."""
    r_x, r_y, r_z = port
    return depth - np.sin(pitch) * r_x + np.sin(roll) * np.cos(pitch) * r_y + np.cos(roll) * np.cos(pitch) * r_z


# ------------------------------------------------------------------ signal
def test_true_and_sensed_rms_of_the_same_run_differ_as_their_errors_do():
    n = 3000
    rng = np.random.default_rng(1)
    pitch = 0.01 * np.sign(np.sin(np.arange(n)))                  # true error +-0.01 rad: RMS 0.01
    sensed = pitch + rng.normal(0.0, 0.03, n)                     # the AHRS adds 0.03 rad of noise
    tel = telemetry(n, pitch_rad=pitch, ahrs_pitch_rad=sensed, roll_rad=np.full(n, 0.02),
                    ahrs_roll_rad=np.full(n, -0.01))
    assert evaluate(tel, "rmse_pitch_rad") == pytest.approx(0.01, rel=1e-3)
    assert evaluate(tel, "rmse_pitch_rad", signal="true") == pytest.approx(0.01, rel=1e-3)
    assert evaluate(tel, "rmse_pitch_rad", signal="sensed") == pytest.approx(math.sqrt(0.01**2 + 0.03**2), rel=0.03)
    assert evaluate(tel, "rmse_roll_rad", signal="sensed") == pytest.approx(0.01)
    with pytest.raises(ValueError, match="'true', 'sensed'|true, sensed"):
        evaluate(tel, "rmse_pitch_rad", signal="measured")


def test_sensed_depth_is_the_body_origin_from_the_port_and_the_sensed_attitude():
    n = 500
    roll, pitch = np.full(n, 0.2), np.linspace(-0.3, 0.3, n)
    depth = np.full(n, 1.2)
    tel = telemetry(n, depth_m=depth, ref_depth_m=depth, sensor_depth_m=port_depth(depth, roll, pitch),
                    ahrs_roll_rad=roll, ahrs_pitch_rad=pitch)
    port = (PLANT["sensor_x"], PLANT["sensor_y"], PLANT["sensor_z"])
    assert np.allclose(sensed_depth_m(tel, port), depth)
    assert evaluate(tel, "rmse_depth_m", signal="sensed") == pytest.approx(0.0, abs=1e-12)
    moved = (0.1, -0.05, -0.1)                                    # a scenario's [plant] moving the port
    tel2 = telemetry(n, depth_m=depth, ref_depth_m=depth, sensor_depth_m=port_depth(depth, roll, pitch, moved),
                     ahrs_roll_rad=roll, ahrs_pitch_rad=pitch)
    context = {"sensor_x": 0.1, "sensor_y": -0.05, "sensor_z": -0.1}
    assert evaluate(tel2, "rmse_depth_m", context, signal="sensed") == pytest.approx(0.0, abs=1e-12)
    assert evaluate(tel2, "rmse_depth_m", signal="sensed") > 0.01     # the packaged port: wrong for this robot


def test_step_response_metrics_take_the_sensed_signal():
    n = 6000
    t = np.arange(n) * DT
    ref = np.where(t < 10.0, 1.0, 1.5)
    true = np.where(t < 10.0, 1.0, 1.5 + 0.1 * np.exp(-(t - 10.0)) * (t >= 10.0))     # 20 % beyond at once
    sensed_origin = np.where(t < 10.0, 1.0, 1.5 + 0.05 * np.exp(-(t - 10.0)))          # the sensor saw 10 %
    tel = telemetry(n, depth_m=true, ref_depth_m=ref, sensor_depth_m=port_depth(sensed_origin, 0.0, 0.0))
    assert evaluate(tel, "max_overshoot_pct") == pytest.approx(20.0, rel=1e-3)
    assert evaluate(tel, "max_overshoot_pct", signal="sensed") == pytest.approx(10.0, rel=1e-3)
    assert evaluate(tel, "max_settling_time_s", signal="sensed") < evaluate(tel, "max_settling_time_s")
    assert evaluate(tel, "max_abs_depth_error_m", signal="sensed") == pytest.approx(0.05, rel=1e-3)


def test_every_tracking_metric_takes_signal_with_true_as_its_default():
    for name in TRACKING:
        p = parameters(name)["signal"]
        assert p.default == "true" and p.choices == ("true", "sensed") and p.describes, name


# ------------------------------------------------------------------ window
def released_run(n: int = 10_000, release_s: float = 40.0) -> Telemetry:
    """100 s, grasp at 10 s, release at ``release_s``; pitch error 0.1 rad until 60.5 s and 1.0 rad after."""
    t = np.arange(n) * DT
    attached = ((t >= 10.0) & (t < release_s)).astype(float)
    stage = np.where(t < 5.0, 0, np.where(t < 10.0, 1, np.where(t < 30.0, 3, 4))).astype(float)
    return telemetry(n, stage=stage, payload_attached=attached, pitch_rad=np.where(t < 60.5, 0.1, 1.0))


def test_until_release_plus_s_ends_the_window_after_the_first_release():
    tel = released_run()
    assert evaluate(tel, "rmse_pitch_rad", until_release_plus_s=20.0) == pytest.approx(0.1)
    assert evaluate(tel, "rmse_pitch_rad", until_release_plus_s=0.0) == pytest.approx(0.1)
    whole = evaluate(tel, "rmse_pitch_rad")      # samples: 5.00-60.49 s at 0.1 (5550), 60.50-99.99 s at 1.0 (3950)
    assert whole == pytest.approx(math.sqrt((5550 * 0.01 + 3950 * 1.0) / 9500))
    assert evaluate(tel, "rmse_pitch_rad", until_release_plus_s=40.0) == pytest.approx(   # to 80.00 s included
        math.sqrt((5550 * 0.01 + 1951 * 1.0) / 7501))
    never = telemetry(10_000, pitch_rad=np.full(10_000, 0.3), payload_attached=np.r_[np.zeros(100), np.ones(9900)])
    assert evaluate(never, "rmse_pitch_rad", until_release_plus_s=1.0) == pytest.approx(0.3)   # no release: to the end


def test_stages_choose_the_samples_counted():
    tel = released_run()
    t = tel.time_s
    tel = telemetry(len(t), stage=tel.stage, payload_attached=tel.payload_attached,
                    pitch_rad=np.where(tel.stage == 3, 0.2, 0.05))
    assert evaluate(tel, "rmse_pitch_rad", stages=(3,)) == pytest.approx(0.2)
    assert evaluate(tel, "rmse_pitch_rad", stages=(1, 4)) == pytest.approx(0.05)
    assert evaluate(tel, "rmse_pitch_rad", stages=(0, 1, 2, 3, 4)) == pytest.approx(
        math.sqrt((80 * 0.05**2 + 20 * 0.2**2) / 100), rel=1e-3)


# ------------------------------------------------------------------ bounds: parameters checked and said
def ball_with(params: dict):
    return load(resolve_scenario("ball"), overrides={"bounds.1.params": params})     # the pitch RMS bound


def test_bounds_take_signal_stages_and_the_release_window_and_say_them():
    s = ball_with({"signal": "sensed", "stages": [1, 2, 3, 4], "until_release_plus_s": 20})
    bound = s.bounds[1]
    assert dict(bound.params) == {"signal": "sensed", "stages": (1, 2, 3, 4), "until_release_plus_s": 20.0}
    assert bound.about == "signal = sensed, stages = [1, 2, 3, 4], until_release_plus_s = 20.0"
    assert s.bounds[0].about == "signal = sensed, stages = [1, 2, 3, 4], until_release_plus_s = 20.0"  # the ball's
    plain = load(resolve_scenario("ball"), overrides={"bounds.0.params": {}}).bounds[0]
    assert plain.about == "signal = true, stages = [1, 2, 3, 4]"                  # the default, said
    tel = released_run()
    sensed = telemetry(len(tel), stage=tel.stage, payload_attached=tel.payload_attached,
                       pitch_rad=np.zeros(len(tel)), ahrs_pitch_rad=np.where(tel.time_s < 60.5, 0.01, 0.5))
    results = evaluate_bounds(s, sensed)
    pitch = results[1].as_dict()
    assert pitch["value"] == pytest.approx(0.01) and pitch["passed"] is True   # 0.5 rad after 60 s: not counted
    assert pitch["doc"].endswith("[signal = sensed, stages = [1, 2, 3, 4], until_release_plus_s = 20.0]")
    assert pitch["params"]["stages"] == [1, 2, 3, 4]
    assert results[0].as_dict()["doc"] == "[signal = sensed, stages = [1, 2, 3, 4], until_release_plus_s = 20.0]"


@pytest.mark.parametrize("params, key, expected", [
    ({"signal": "measured"}, "signal", "one of 'true', 'sensed'"),
    ({"signal": 1.0}, "signal", "a string"),
    ({"stages": [1.5, 2]}, "stages", "whole numbers"),
    ({"stages": [1, 7]}, "stages[1]", "<= 4"),
    ({"stages": "1-4"}, "stages", "a list of numbers"),
    ({"until_release_plus_s": -1.0}, "until_release_plus_s", ">= 0"),
    ({"until_release_plus_s": "20 s"}, "until_release_plus_s", "a number"),
    ({"window": 3.0}, "window", "a parameter of rmse_pitch_rad"),
])
def test_a_bad_bound_parameter_names_the_file_the_key_and_what_was_expected(params, key, expected):
    with pytest.raises(ScenarioError) as err:
        ball_with(params)
    text = str(err.value)
    assert "ball.toml" in text and f"[[bounds]][1].params.{key}" in text and expected in text


def test_the_old_float_parameters_still_load_as_before():
    s = load(resolve_scenario("faults/sensor_freeze"))
    assert any(dict(b.params) == {"exclude_after_step_s": 5.0} for b in s.bounds)
    gripper = load(resolve_scenario("faults/gripper_open"))
    assert any(dict(b.params).get("target_x_m") == -1.0 for b in gripper.bounds)


def test_bench_list_keys_lists_every_metric_with_the_new_parameters():
    text = "\n".join(key_reference())
    assert text == "\n".join(key_reference())                       # nothing from the run
    reference = "\n".join(metric_reference())
    assert reference in text
    block = text.split("  rmse_pitch_rad (rad)")[1].split("\n  rmse_roll_rad")[0]
    for line in ('signal = "true"', "one of 'true', 'sensed'", "stages = [1, 2, 3, 4]", "until_release_plus_s (unset)"):
        assert line in block, line


# ------------------------------------------------------------------ summary.json
def test_the_summary_has_the_rms_on_both_signals_and_says_which_is_which():
    columns = {name: np.zeros(1000) for name in COLUMNS}
    columns.update(time_s=np.arange(1000) * DT, stage=np.ones(1000), pitch_rad=np.full(1000, 0.01),
                   ahrs_pitch_rad=np.full(1000, 0.04), sensor_depth_m=port_depth(np.zeros(1000), 0.0, 0.04))
    tel = Telemetry(columns)
    summary = summary_metrics(tel)
    assert summary["rmse"]["pitch_rad"] == pytest.approx(0.01)
    assert summary["rmse_sensed"]["pitch_rad"] == pytest.approx(0.04)
    assert summary["rmse_sensed"]["depth_m"] == pytest.approx(0.0, abs=1e-12)
    assert summary["signals"]["rmse"] == "true" and summary["signals"]["rmse_sensed"] == "sensed"
    no_sensors = Telemetry({k: tel[k] for k in tel.names if not k.startswith(("ahrs_", "sensor_"))})
    assert summary_metrics(no_sensors)["rmse_sensed"] == {"depth_m": None, "pitch_rad": None, "roll_rad": None,
                                                         "yaw_rad": None}
