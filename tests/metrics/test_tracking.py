"""Metrics on synthetic telemetry with known answers."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from bench.params import load as load_parameters
from bench.metrics import (
    METRICS, evaluate, parameters, reference_steps, rmse, step_responses, summary_metrics, wrap_angle,
)
from bench.report.synthetic import synthetic_telemetry
from bench.telemetry.table import Telemetry

DT = 0.01


def telemetry(n: int, **columns) -> Telemetry:
    """n samples at 10 ms, all in stage 1 unless given; zero for the kinematic columns not given."""
    base = {"time_s": np.arange(n) * DT, "stage": np.ones(n)}
    for name in ("roll_rad", "pitch_rad", "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps"):
        base[name] = np.zeros(n)
    base.update(columns)
    return Telemetry(base)


def second_order_step(t, zeta, omega_n):
    wd = omega_n * math.sqrt(1 - zeta**2)
    return 1 - np.exp(-zeta * omega_n * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))


# ------------------------------------------------------------------ RMS error
def test_rmse_of_a_sine_error_is_amplitude_over_sqrt2():
    n, amplitude = 10_000, 0.07                      # 100 s, 20 whole periods of 5 s
    t = np.arange(n) * DT
    ref = np.full(n, 1.2)
    tel = telemetry(n, depth_m=ref + amplitude * np.sin(2 * np.pi * t / 5.0), ref_depth_m=ref)
    assert evaluate(tel, "rmse_depth_m") == pytest.approx(amplitude / math.sqrt(2), rel=1e-3)


def test_rmse_counts_stages_1_to_4_only():
    n = 2000
    stage = np.r_[np.zeros(500), np.ones(500), np.full(500, 3), np.full(500, 4)]
    error = np.r_[np.full(500, 5.0), np.full(1500, 0.1)]   # the pre-roll is far off
    tel = telemetry(n, stage=stage, pitch_rad=error, ref_pitch_rad=np.zeros(n))
    assert evaluate(tel, "rmse_pitch_rad") == pytest.approx(0.1)


def test_rmse_sensed_uses_the_sensor_columns():
    n = 1000
    port_z = load_parameters().values("plant")["sensor_z"]          # the port, above the body origin
    tel = telemetry(n, depth_m=np.ones(n), sensor_depth_m=np.full(n, 1.3 + port_z), ref_depth_m=np.ones(n),
                    ahrs_roll_rad=np.zeros(n), ahrs_pitch_rad=np.zeros(n))
    assert evaluate(tel, "rmse_depth_m") == pytest.approx(0.0)
    assert evaluate(tel, "rmse_depth_m", signal="sensed") == pytest.approx(0.3)


def test_yaw_error_wraps_around_pi():
    n = 1000
    tel = telemetry(n, yaw_rad=np.full(n, -math.pi + 0.05), ref_yaw_rad=np.full(n, math.pi - 0.05))
    assert evaluate(tel, "rmse_yaw_rad") == pytest.approx(0.1, abs=1e-12)
    # Without wrapping the same samples would give 2 pi - 0.1.
    assert rmse(tel.yaw_rad, tel.ref_yaw_rad) == pytest.approx(2 * math.pi - 0.1)


@given(st.floats(-50.0, 50.0, allow_nan=False))
def test_wrap_angle_lands_in_half_open_interval_and_keeps_the_angle(angle):
    wrapped = float(wrap_angle(angle))
    assert -math.pi < wrapped <= math.pi
    assert math.cos(wrapped) == pytest.approx(math.cos(angle), abs=1e-9)
    assert math.sin(wrapped) == pytest.approx(math.sin(angle), abs=1e-9)


def test_rmse_without_samples_is_nan():
    tel = telemetry(100, stage=np.zeros(100), depth_m=np.ones(100), ref_depth_m=np.zeros(100))
    assert math.isnan(evaluate(tel, "rmse_depth_m"))


def test_exclude_after_step_leaves_out_the_transient():
    n = 3000
    ref = np.where(np.arange(n) < 1000, 0.5, 1.0)
    depth = np.where((np.arange(n) >= 1000) & (np.arange(n) < 1200), 0.5, ref)  # 2 s late
    tel = telemetry(n, depth_m=depth, ref_depth_m=ref)
    assert evaluate(tel, "rmse_depth_m") == pytest.approx(0.5 * math.sqrt(200 / n))
    assert evaluate(tel, "rmse_depth_m", exclude_after_step_s=2.0) == pytest.approx(0.0)
    assert evaluate(tel, "max_abs_depth_error_m") == pytest.approx(0.5)


# ------------------------------------------------------------------ steps
def step_run(initial, final, response, n=4000, start=500):
    ref = np.where(np.arange(n) < start, initial, final)
    depth = initial + (final - initial) * np.where(np.arange(n) < start, 0.0, response(np.arange(n) - start))
    return telemetry(n, depth_m=depth, ref_depth_m=ref)


@pytest.mark.parametrize("initial, final", [(0.5, 1.0), (1.4, 0.9)])
def test_step_with_twenty_percent_overshoot(initial, final):
    log = math.log(0.2)
    zeta = -log / math.sqrt(math.pi**2 + log**2)
    tel = step_run(initial, final, lambda k: second_order_step(k * DT, zeta, 1.5))
    assert evaluate(tel, "max_overshoot_pct") == pytest.approx(20.0, abs=0.5)
    [step] = step_responses(tel)
    assert step.size == pytest.approx(final - initial)
    assert step.start_s == pytest.approx(5.0)
    assert step.peak_s - step.start_s == pytest.approx(math.pi / (1.5 * math.sqrt(1 - zeta**2)), abs=DT)


@pytest.mark.parametrize("initial, final", [(1.0, 0.5), (0.5, 1.0)])
def test_overshoot_counts_from_where_the_response_settles_off_the_reference(initial, final):
    """A controller without integral action settles off its reference (7 cm above it here, an
    uncompensated buoyancy): the overshoot of a step is the peak past the settled depth (20 %), neither
    20 % + 14 % (up) nor 20 % - 14 % (down) as it would be counted from the reference."""
    log = math.log(0.2)
    zeta = -log / math.sqrt(math.pi**2 + log**2)
    tel = step_run(initial, final, lambda k: second_order_step(k * DT, zeta, 1.5))
    tel = telemetry(len(tel.time_s), depth_m=tel.depth_m - 0.07, ref_depth_m=tel.ref_depth_m)   # 7 cm high
    assert evaluate(tel, "max_overshoot_pct") == pytest.approx(20.0, abs=0.5)
    short = step_run(initial, final, lambda k: second_order_step(k * DT, zeta, 1.5), n=1200)   # 7 s window
    short = telemetry(len(short.time_s), depth_m=short.depth_m - 0.07, ref_depth_m=short.ref_depth_m)
    up = final < initial                                      # 7 cm high is past an upward step's reference
    expected = 20.0 + (14.0 if up else -14.0)                 # too short to settle: from the reference
    assert evaluate(short, "max_overshoot_pct") == pytest.approx(expected, abs=0.5)


def test_overshoot_of_the_steps_of_chosen_stages_only():
    """``stages``: only the steps that start in them count (the plant's bound judges the loop before the
    grasp); a 60 % overshoot in stage 3 is left out, a 20 % one in stage 2 counted."""
    log20, log60 = math.log(0.2), math.log(0.6)
    z20, z60 = (-g / math.sqrt(math.pi**2 + g**2) for g in (log20, log60))
    n, start = 8000, 4000
    first = step_run(0.5, 1.0, lambda k: second_order_step(k * DT, z20, 1.5), n=start)
    second = step_run(1.0, 0.5, lambda k: second_order_step(k * DT, z60, 1.5), n=start)
    tel = telemetry(n, depth_m=np.concatenate([first.depth_m, second.depth_m]),
                    ref_depth_m=np.concatenate([first.ref_depth_m, second.ref_depth_m]),
                    stage=np.where(np.arange(n) < start, 2.0, 3.0))
    assert evaluate(tel, "max_overshoot_pct") == pytest.approx(60.0, abs=0.5)
    assert evaluate(tel, "max_overshoot_pct", stages=[1, 2]) == pytest.approx(20.0, abs=0.5)
    assert evaluate(tel, "max_overshoot_pct", stages=[3]) == pytest.approx(60.0, abs=0.5)


def test_first_order_step_settles_at_tau_ln20_without_overshoot():
    tau = 2.0
    tel = step_run(0.5, 1.0, lambda k: 1 - np.exp(-k * DT / tau))
    [step] = step_responses(tel, band_fraction=0.05)
    assert step.overshoot_pct == 0.0
    assert step.settling_time_s == pytest.approx(tau * math.log(20), abs=DT)
    assert evaluate(tel, "max_settling_time_s") == pytest.approx(tau * math.log(20), abs=DT)


def test_step_that_never_settles_has_infinite_settling_time():
    tel = step_run(0.5, 1.0, lambda k: 0.5 * np.ones_like(k, dtype=float))
    assert evaluate(tel, "max_settling_time_s") == math.inf


def test_a_ramped_reference_is_one_step_and_small_steps_are_ignored():
    n = 4000
    ref = np.full(n, 0.5)
    ref[1000:1050] = np.linspace(0.51, 1.0, 50)       # pilot ramps 0.5 m in 0.5 s
    ref[1050:] = 1.0
    ref[3000:] = 1.1                                  # a 0.1 m nudge: below the 0.2 m threshold
    tel = telemetry(n, depth_m=ref.copy(), ref_depth_m=ref)
    steps = reference_steps(tel, "ref_depth_m", 0.2)
    assert [(s.initial, s.final) for s in steps] == [(0.5, 1.0)]
    assert steps[0].window_end == 3000                # the window ends at the next change
    assert evaluate(tel, "reference_step_count") == 1.0
    assert evaluate(tel, "reference_step_count", threshold=0.05) == 2.0


def test_overshoot_without_steps_is_nan_so_bounds_fail():
    tel = telemetry(1000, depth_m=np.ones(1000), ref_depth_m=np.ones(1000))
    value = evaluate(tel, "max_overshoot_pct")
    assert math.isnan(value) and not value <= 25.0


# ------------------------------------------------------------------ procedure
def grasp_run(n=1000, grasp_at=400, release_at=800, tries_at_grasp=3):
    tries = np.minimum(np.arange(n) // 100, tries_at_grasp).astype(float)
    attached = ((np.arange(n) >= grasp_at) & (np.arange(n) < release_at)).astype(float)
    obj_x = np.where(np.arange(n) < release_at, 0.0, np.linspace(0.0, 1.0, n))
    return telemetry(n, **{"try": tries}, payload_attached=attached, object_x_m=obj_x, object_y_m=np.ones(n))


def test_grasp_tries_is_the_try_at_capture():
    tel = grasp_run(tries_at_grasp=3)
    assert evaluate(tel, "grasp_tries") == 3.0
    assert evaluate(tel, "grasp_time_s") == pytest.approx(4.0)


def test_no_capture_gives_nan_tries():
    tel = grasp_run(grasp_at=2000, release_at=3000)
    assert math.isnan(evaluate(tel, "grasp_tries"))
    assert math.isnan(evaluate(tel, "release_distance_m", target_x_m=0.0, target_y_m=0.0))


def test_release_distance_at_end_and_after_settle():
    tel = grasp_run()
    # At the end: object at (1, 1); target (1, 0) -> 1 m.
    assert evaluate(tel, "release_distance_m", target_x_m=1.0, target_y_m=0.0) == pytest.approx(1.0)
    # 1 s after the release (sample 900): x = 0.9 -> distance hypot(0.1, 1).
    k = 900
    expected = math.hypot(tel.object_x_m[k] - 1.0, 1.0)
    assert evaluate(tel, "release_distance_m", target_x_m=1.0, target_y_m=0.0, settle_s=1.0) == pytest.approx(expected)
    assert evaluate(tel, "release_in_zone", target_x_m=1.0, target_y_m=0.5, radius_m=0.6) == 1.0
    assert evaluate(tel, "release_in_zone", target_x_m=1.0, target_y_m=0.5, radius_m=0.4) == 0.0


def test_carry_distance_is_from_where_the_object_was_taken_to_where_it_lies_after_the_release():
    tel = grasp_run()                     # taken at (0, 1) (sample 400), released at sample 800, at (1, 1) in the end
    assert evaluate(tel, "carry_distance_m") == pytest.approx(1.0)
    assert evaluate(tel, "carry_distance_m", settle_s=1.0) == pytest.approx(tel.object_x_m[900])
    dropped = telemetry(1000, **{"try": np.ones(1000)}, payload_attached=tel.payload_attached,
                        object_x_m=np.full(1000, 0.5), object_y_m=np.full(1000, -0.4))
    assert evaluate(dropped, "carry_distance_m") == 0.0                  # let go where it was taken
    assert math.isnan(evaluate(grasp_run(grasp_at=2000, release_at=3000), "carry_distance_m"))   # never taken
    assert math.isnan(evaluate(grasp_run(release_at=2000), "carry_distance_m"))                 # never released


def test_floor_impact_speed_is_the_depth_rate_at_touchdown():
    n = 500
    contact = (np.arange(n) >= 300).astype(float)
    w = np.where(np.arange(n) < 300, 0.4, 0.0)          # falling at 0.4 m/s until it lands
    theta = np.full(n, -0.3)                            # nose up: surging forward also goes down
    u = np.full(n, 0.5)
    tel = telemetry(n, contact=contact, w_mps=w, u_mps=u, pitch_rad=theta)
    expected = -math.sin(-0.3) * 0.5 + math.cos(-0.3) * 0.4
    assert evaluate(tel, "floor_impact_speed_mps") == pytest.approx(expected)
    assert evaluate(telemetry(n, contact=np.zeros(n)), "floor_impact_speed_mps") == 0.0


def test_floor_force_from_the_penetration_of_the_skids():
    plant = load_parameters().values("plant")
    n = 100
    z = np.full(n, plant["floor_depth"] - plant["skid_z"] + 0.01)   # 1 cm into the floor, at rest
    tel = telemetry(n, z_m=z)
    assert evaluate(tel, "max_floor_force_N") == pytest.approx(plant["floor_k"] * 0.01)
    assert evaluate(telemetry(n, z_m=z - 0.1), "max_floor_force_N") == 0.0


def test_saturation_fractions():
    n = 1000
    stage = np.r_[np.ones(500), np.full(500, 3)]
    saturation = np.zeros(n)
    saturation[:50] = 1            # 10 % of stage 1
    saturation[500:700] = 2        # 40 % of stage 3
    tel = telemetry(n, stage=stage, saturation=saturation)
    assert evaluate(tel, "saturation_fraction") == pytest.approx(0.25)
    assert evaluate(tel, "saturation_fraction", min_code=2) == pytest.approx(0.2)
    assert evaluate(tel, "max_stage_saturation_fraction") == pytest.approx(0.4)


# ------------------------------------------------------------------ registry
def test_unknown_metric_and_bad_parameter_name_what_is_accepted():
    tel = telemetry(10, depth_m=np.zeros(10), ref_depth_m=np.zeros(10))
    with pytest.raises(KeyError, match="rmse_depth_m"):
        evaluate(tel, "rmse_dept_m")
    with pytest.raises(TypeError, match="exclude_after_step_s"):
        evaluate(tel, "rmse_depth_m", exclude_s=1.0)
    with pytest.raises(TypeError, match="target_x_m"):
        evaluate(tel, "release_distance_m")
    assert set(parameters("release_in_zone")) == {"target_x_m", "target_y_m", "radius_m", "settle_s"}


def test_every_metric_is_documented_and_finds_its_data_in_a_full_run():
    """A full four-stage run holds what every metric reads: none gives nan ("nothing to compute on")."""
    tel = synthetic_telemetry(np.random.default_rng(3), duration_s=60.0)
    required = {"target_x_m": 1.4, "target_y_m": -0.5, "radius_m": 0.3}
    for name, func in METRICS.items():
        assert func.__doc__ and len(func.__doc__) > 30, name
        params = {k: v for k, v in required.items() if k in parameters(name)}
        assert not math.isnan(evaluate(tel, name, **params)), name


def test_summary_metrics_recover_the_synthetic_run():
    tel = synthetic_telemetry(np.random.default_rng(4), overshoot=0.2, grasp_tries=3)
    summary = summary_metrics(tel)
    assert set(summary["rmse"]) == {"depth_m", "pitch_rad", "roll_rad", "yaw_rad"}
    assert summary["grasp_tries"] == 3.0
    assert summary["stages_reached"] == 4.0
    assert summary["max_overshoot_pct"] == pytest.approx(20.0, abs=0.5)
    assert len(summary["depth_steps"]) >= 4


def test_every_metric_has_a_unit():
    from bench.metrics import metric_units
    units = metric_units()
    assert set(units) == set(METRICS)
    assert units["rmse_depth_m"] == "m" and units["max_overshoot_pct"] == "%" and units["grasp_tries"] == "1"
    assert units["floor_impact_speed_mps"] == "m/s" and units["max_floor_force_N"] == "N"


def test_context_gives_the_scenario_plant_to_the_metrics_that_take_it():
    plant = load_parameters().values("plant")
    n = 100
    z = np.full(n, 1.8 - plant["skid_z"] + 0.02)           # 2 cm into a 1.8 m floor, well above 2 m
    tel = telemetry(n, z_m=z, depth_m=z, ref_depth_m=z)
    assert evaluate(tel, "max_floor_force_N") == 0.0        # packaged floor_depth: no contact
    context = {"floor_depth": 1.8, "tether_k": 0.05}        # tether_k: taken by no metric, ignored
    assert evaluate(tel, "max_floor_force_N", context) == pytest.approx(plant["floor_k"] * 0.02)
    assert evaluate(tel, "rmse_depth_m", context) == 0.0
    assert evaluate(tel, "max_floor_force_N", context, floor_depth=2.5) == 0.0   # params win


def test_summary_metrics_are_json_ready():
    import json
    tel = synthetic_telemetry(np.random.default_rng(5), duration_s=40.0)
    summary = summary_metrics(tel)
    text = json.dumps(summary, allow_nan=False)              # raises on nan / inf
    assert summary["max_settling_time_s"] is None            # the step into the floor never settles
    assert any(step["settling_time_s"] is None for step in summary["depth_steps"])
    assert json.loads(text)["rmse"]["depth_m"] > 0
