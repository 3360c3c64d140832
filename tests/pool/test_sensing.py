"""The sensors in the pool ([pool.ahrs], [pool.depth_sensor], [pool.latency]): statistics, physics, wiring.

Device-level tests on known truths (no FMU, no bus): noise statistics over long series, vibration against
rotor speed, the dynamic pressure at a known speed, the wash, the drifts, the latency in whole steps, and
that a model off changes nothing (neither the readings nor the other models' draws).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench import params
from bench.canbus import codec
from bench.canbus.attitude import euler_from_quaternion_xyzw
from bench.cosim.restbus import build_nodes
from bench.pool.noise import GaussMarkov, child_rng
from bench.pool.sensing import (
    AhrsPoolError, Delay, DepthPoolError, attach, latency_steps, vibration_scale,
)
from bench.devices.sensors import DepthSensorModel, ImuAhrsModel
from bench.fmu.variables import INDEX, OUTPUTS
from bench.canbus import ids
from bench.scenario.loader import load
from bench.scenario.pool import Pool
from bench.scenario.pool.sensing import Ahrs, DepthSensor, Latency
from bench.scenario.resolve import resolve_scenario
from bench.scenario.schema import ScenarioError

ROBOT = params.load()
SENSORS = ROBOT.values("sensors")
PLANT = ROBOT.values("plant")
QUIET = {"gyro_noise_density": 0.0, "accel_noise_density": 0.0, "attitude_noise": 0.0, "gyro_bias": 0.0}
RATE_HZ = 100.0


def outputs(**values: float) -> list[float]:
    """Plant outputs y at rest at 1 m (level, specific force (0, 0, -g)), with ``values`` by FMU name."""
    y = [0.0] * len(OUTPUTS)
    y[INDEX["z"]] = y[INDEX["depth"]] = 1.0
    y[INDEX["pressure"]] = PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * (1.0 + PLANT["sensor_z"])
    y[INDEX["f_z"]] = -PLANT["g"]
    for name, value in values.items():
        y[INDEX[name]] = value
    return y


def quiet_ahrs(seed: int = 1) -> ImuAhrsModel:
    return ImuAhrsModel({**SENSORS, **QUIET}, np.random.default_rng(seed), RATE_HZ)


def pool_of(**models) -> Pool:
    return Pool(models=models)


def read_ahrs(sensor: ImuAhrsModel, y, rpm, n: int) -> np.ndarray:
    """n samples (rows: gyro p q r, specific force x y z, Euler roll pitch yaw) of ``sensor`` at y and rpm."""
    rows = []
    for k in range(n):
        sensor.rotor_rpm = rpm
        sensor.sense(y)
        s = sensor.sample()
        rows.append([*s.omega_rad_s, *s.specific_force_m_s2, *s.euler_rad])
    return np.array(rows)


# ---------------------------------------------------------------------- declarations
def test_the_three_models_load_with_only_a_source_and_physical_defaults():
    s = load(resolve_scenario("ball"), overrides={"pool": {}, **{f"pool.{n}.source": "assumed" for n in
                                                                 ("ahrs", "depth_sensor", "latency")}})
    assert s.pool.get("ahrs") == Ahrs(source="assumed")
    assert s.pool.get("depth_sensor").wash_weights == (1.0, 1.0, 1.0, 1.0)
    assert 0.01 <= s.pool.get("latency").latency_s <= 0.1                 # tens of ms


@pytest.mark.parametrize("key, value, expected", [
    ("pool.ahrs.drift_correlation_s", 0.0, "> 0"),
    ("pool.ahrs.attitude_vibration_rad", -0.1, ">= 0"),
    ("pool.depth_sensor.wash_weights", [1.0, 1.0], "a list of 4 numbers"),
    ("pool.latency.latency_s", 2.0, "<= 1"),
])
def test_bad_values_name_the_file_the_key_and_what_was_expected(key, value, expected):
    with pytest.raises(ScenarioError) as err:
        load(resolve_scenario("ball"), overrides={key: value, key.rsplit(".", 1)[0] + ".source": "assumed"})
    text = str(err.value)
    assert "ball.toml" in text and f"[{key.rsplit('.', 1)[0]}].{key.rsplit('.', 1)[1]}" in text and expected in text


# ---------------------------------------------------------------------- building blocks
def test_each_model_has_its_own_repeatable_stream_of_the_seed():
    a, b = child_rng(7, "ahrs").standard_normal(5), child_rng(7, "ahrs").standard_normal(5)
    assert np.array_equal(a, b)
    assert not np.allclose(a, child_rng(7, "depth_sensor").standard_normal(5))
    assert not np.allclose(a, child_rng(8, "ahrs").standard_normal(5))
    assert not np.allclose(a, np.random.default_rng(7).standard_normal(5))       # not the run's shared stream


def test_vibration_scale_is_zero_at_rest_one_at_the_reference_and_grows_with_the_square_of_the_speed():
    assert vibration_scale([0.0] * 4, 1000.0) == 0.0
    assert vibration_scale([1000.0, -1000.0, 1000.0, -1000.0], 1000.0) == pytest.approx(1.0)
    assert vibration_scale([2000.0] * 4, 1000.0) == pytest.approx(4.0)
    assert vibration_scale([1000.0, 0.0, 0.0, 0.0], 1000.0) == pytest.approx(0.5)     # powers add: sqrt(1/4)


def test_gauss_markov_has_its_stationary_std_and_correlation_time():
    rng = np.random.default_rng(3)
    sigma, tau, dt, n = 0.02, 2.0, 0.01, 400_000
    gm = GaussMarkov((sigma,), tau, dt, start=rng.standard_normal(1).tolist())
    x = np.array([gm.drive([z])[0] for z in rng.standard_normal(n).tolist()])
    assert x.std() == pytest.approx(sigma, rel=0.06)                     # 2000 correlation times
    lag = int(tau / dt)
    assert np.corrcoef(x[:-lag], x[lag:])[0, 1] == pytest.approx(math.exp(-1.0), abs=0.05)
    assert np.corrcoef(x[:-1], x[1:])[0, 1] == pytest.approx(math.exp(-dt / tau), abs=0.002)


def test_delay_gives_what_was_pushed_n_pushes_ago_and_the_first_item_before():
    d = Delay(3)
    assert [d.push(k) for k in range(7)] == [0, 0, 0, 0, 1, 2, 3]
    assert [Delay(0).push(k) for k in range(3)] == [0, 1, 2]
    assert latency_steps(0.04, 0.01) == 4 and latency_steps(0.044, 0.01) == 4 and latency_steps(0.046, 0.01) == 5
    with pytest.raises(ValueError, match="steps"):
        Delay(-1)


# ---------------------------------------------------------------------- AHRS
def test_ahrs_vibration_std_matches_the_declaration_and_grows_with_rotor_speed():
    model = Ahrs(source="assumed", tilt_drift_rad=0.0, yaw_drift_rad=0.0)
    sensor = attach(quiet_ahrs(), pool_of(ahrs=model), 5, 0.01, PLANT)
    y = outputs(phi=0.1, theta=-0.05, psi=1.0)
    truth = np.array([0, 0, 0, 0, 0, -PLANT["g"], 0.1, -0.05, 1.0])
    stds = {}
    for rpm in (500.0, 1000.0, 2000.0):
        err = read_ahrs(sensor, y, [rpm, -rpm, rpm, -rpm], 20_000) - truth
        stds[rpm] = err.std(axis=0)
        expected = (rpm / model.reference_rpm) ** 2 * np.array(
            [model.gyro_vibration_radps] * 3 + [model.accel_vibration_mps2] * 3 + [model.attitude_vibration_rad] * 3)
        assert stds[rpm] == pytest.approx(expected, rel=0.03)
        assert np.abs(err.mean(axis=0)) == pytest.approx(np.zeros(9), abs=4 * expected.max() / math.sqrt(20_000))
    assert np.all(stds[2000.0] > 3.5 * stds[1000.0]) and np.all(stds[1000.0] > 3.5 * stds[500.0])
    at_rest = read_ahrs(sensor, y, [0.0] * 4, 100) - truth
    assert np.abs(at_rest).max() < 1e-12                                  # rotors stopped: no vibration


def test_ahrs_attitude_drift_is_slow_with_the_declared_std_on_each_angle():
    model = Ahrs(source="assumed", gyro_vibration_radps=0.0, accel_vibration_mps2=0.0, attitude_vibration_rad=0.0,
                 tilt_drift_rad=0.004, yaw_drift_rad=0.03, drift_correlation_s=2.0)
    sensor = attach(quiet_ahrs(), pool_of(ahrs=model), 5, 0.01, PLANT)
    euler = read_ahrs(sensor, outputs(), [1500.0] * 4, 100_000)[:, 6:]   # 1000 s, 500 correlation times
    assert euler.std(axis=0) == pytest.approx([0.004, 0.004, 0.03], rel=0.12)
    assert np.corrcoef(euler[:-1, 1], euler[1:, 1])[0, 1] == pytest.approx(math.exp(-0.01 / 2.0), abs=0.002)
    omega_force = read_ahrs(sensor, outputs(), [1500.0] * 4, 10)[:, :6]
    assert np.allclose(omega_force, [0, 0, 0, 0, 0, -PLANT["g"]])         # the filter's error, not the raw IMU's


def test_the_pool_noise_reaches_the_ahrs_solution_the_controller_reads():
    plain, noisy = quiet_ahrs(9), attach(quiet_ahrs(9), pool_of(ahrs=Ahrs(source="assumed")), 5, 0.01, PLANT)
    for sensor in (plain, noisy):
        sensor.rotor_rpm = [1500.0] * 4
        sensor.sense(outputs(theta=0.1))
    a, b = plain.solution(0.0), noisy.solution(0.0)
    assert euler_from_quaternion_xyzw(codec.values(a.orientation_xyzw))[1] == pytest.approx(0.1, abs=1e-3)  # float16
    for field in ("orientation_xyzw", "angular_velocity", "linear_acceleration"):   # quaternion, gyro, accelerometer
        diff = np.abs(np.subtract(codec.values(getattr(b, field)), codec.values(getattr(a, field))))
        assert diff.max() > 1e-3, field


def test_a_sensor_without_pool_models_reads_exactly_as_before_and_draws_the_same():
    y = outputs(phi=0.05, q=0.01)
    reference = read_ahrs(ImuAhrsModel(SENSORS, np.random.default_rng(4), RATE_HZ), y, [1200.0] * 4, 50)
    declared_off = Pool(profile="ideal", models={"ahrs": Ahrs(source="a"), "latency": Latency(source="a")})
    sensor = attach(ImuAhrsModel(SENSORS, np.random.default_rng(4), RATE_HZ), declared_off, 4, 0.01, PLANT)
    assert sensor.pool is None and sensor.delay is None
    assert np.array_equal(read_ahrs(sensor, y, [1200.0] * 4, 50), reference)
    on = attach(ImuAhrsModel(SENSORS, np.random.default_rng(4), RATE_HZ), pool_of(ahrs=Ahrs(source="a")), 4, 0.01,
                PLANT)
    read_ahrs(on, y, [1200.0] * 4, 50)
    assert on.rng.bit_generator.state == sensor.rng.bit_generator.state     # the shared stream: not one draw more


# ---------------------------------------------------------------------- depth sensor
def exact_depth_sensor(model: DepthSensor, seed: int = 2) -> DepthSensorModel:
    """A depth sensor without datasheet noise and with a negligible quantisation, with ``model`` attached."""
    sensor = DepthSensorModel({**SENSORS, "depth_noise": 0.0, "depth_resolution": 1e-6},
                              np.random.default_rng(seed), 50.0)
    return attach(sensor, pool_of(depth_sensor=model), seed, 0.01, PLANT)


def test_dynamic_pressure_at_a_known_speed_has_the_sign_of_the_port_facing_up():
    model = DepthSensor(source="assumed", wash_Pa_per_N=0.0, drift_Pa=0.0, pressure_coefficient=0.8)
    sensor = exact_depth_sensor(model)
    static = outputs()[INDEX["pressure"]]
    q = 0.5 * PLANT["rho"] * 0.8 * 0.5**2                                 # 0.5 rho C_p v^2 at 0.5 m/s: 99.8 Pa
    for w, expected in ((-0.5, +q), (0.5, -q), (0.0, 0.0)):                # rising (w < 0, NED): reads deeper
        sensor.sense(outputs(w=w))
        assert sensor.reading() - static == pytest.approx(expected, abs=1e-4), w
    sensor.sense(outputs(w=-0.25))
    assert sensor.reading() - static == pytest.approx(q / 4, abs=1e-4)    # quadratic in the speed


def test_dynamic_pressure_takes_the_port_velocity_with_the_body_rates():
    model = DepthSensor(source="assumed", wash_Pa_per_N=0.0, drift_Pa=0.0)
    error = DepthPoolError(model, child_rng(1, "depth_sensor"), 0.02, {**PLANT, "sensor_x": 0.1, "sensor_y": 0.0})
    assert error.port_speed_up_mps(outputs(q=2.0)) == pytest.approx(0.2)  # pitching nose up lifts a port ahead
    assert error.dynamic_Pa(outputs(q=2.0)) == pytest.approx(0.5 * PLANT["rho"] * 0.04)


def test_thruster_wash_is_proportional_to_the_thrust_of_the_weighted_thrusters():
    model = DepthSensor(source="assumed", pressure_coefficient=0.0, drift_Pa=0.0, wash_Pa_per_N=-0.5,
                        wash_weights=(1.0, 1.0, 0.5, 0.0))
    sensor = exact_depth_sensor(model)
    static = outputs()[INDEX["pressure"]]
    sensor.sense(outputs(thrust1=2.0, thrust2=-4.0, thrust3=6.0, thrust4=100.0))
    assert sensor.reading() - static == pytest.approx(-0.5 * (2.0 + 4.0 + 0.5 * 6.0), abs=1e-4)


def test_depth_drift_is_slow_with_the_declared_std():
    model = DepthSensor(source="assumed", pressure_coefficient=0.0, wash_Pa_per_N=0.0, drift_Pa=30.0,
                        drift_correlation_s=5.0)
    sensor = exact_depth_sensor(model)
    sensor.sense(outputs())
    static = outputs()[INDEX["pressure"]]
    drift = np.array([sensor.reading() - static for _ in range(150_000)])   # 3000 s at 50 Hz
    assert drift.std() == pytest.approx(30.0, rel=0.1)
    assert np.corrcoef(drift[:-1], drift[1:])[0, 1] == pytest.approx(math.exp(-0.02 / 5.0), abs=0.002)


# ---------------------------------------------------------------------- latency
def test_latency_shifts_the_sensed_series_by_exactly_n_steps():
    steps = latency_steps(0.05, 0.01)
    pool = pool_of(latency=Latency(source="assumed", latency_s=0.05))
    ahrs = attach(quiet_ahrs(), pool, 1, 0.01, PLANT)
    depth = attach(DepthSensorModel({**SENSORS, "depth_noise": 0.0, "depth_resolution": 1e-6},
                                    np.random.default_rng(1), 100.0), pool, 1, 0.01, PLANT)
    theta = 0.001 * np.arange(200)
    pressure = 1.2e5 + 10.0 * np.arange(200)
    pitch, read = [], []
    for k in range(200):
        y = outputs(theta=float(theta[k]), pressure=float(pressure[k]))
        for sensor in (ahrs, depth):
            sensor.sense(y)
        pitch.append(ahrs.sample().euler_rad[1])
        read.append(depth.reading())
    assert steps == 5
    assert np.allclose(pitch[steps:], theta[:-steps], atol=1e-12) and np.allclose(pitch[:steps], theta[0])
    assert np.allclose(read[steps:], pressure[:-steps], atol=1e-5) and np.allclose(read[:steps], pressure[0])


def test_latency_delays_the_rotor_speeds_the_vibration_comes_from():
    pool = pool_of(latency=Latency(source="a", latency_s=0.02),
                   ahrs=Ahrs(source="a", tilt_drift_rad=0.0, yaw_drift_rad=0.0))
    sensor = attach(quiet_ahrs(), pool, 1, 0.01, PLANT)
    still = read_ahrs(sensor, outputs(), [0.0] * 4, 5)[:, :3]             # gyro: rotors stopped, no vibration
    spun = read_ahrs(sensor, outputs(), [1000.0] * 4, 3)[:, :3]           # the rotors start now
    assert np.abs(still).max() == 0.0
    assert np.abs(spun[:2]).max() == 0.0 and np.abs(spun[2]).min() > 0.0  # felt 2 steps later, with the state


# ---------------------------------------------------------------------- wiring through the restbus builders
def ball(**overrides):
    """The ball without its own [pool.*] (the shipped levels), plus ``overrides``."""
    return load(resolve_scenario("ball"), overrides={"pool": {}, **overrides})


def drive(nodes, n: int = 300) -> tuple[np.ndarray, np.ndarray]:
    """AHRS readings and depth readings of the built nodes over ``n`` steps of a moving truth."""
    ahrs = next(node for node in nodes if node.node_id == ids.NodeId.AHRS)
    depth = next(node for node in nodes if node.node_id == ids.NodeId.DEPTH)
    a, d = [], []
    for k in range(n):
        y = outputs(theta=0.01 * math.sin(0.1 * k), w=0.2 * math.cos(0.05 * k), thrust1=2.0)
        for sensor in (ahrs, depth):
            sensor.rotor_rpm = [800.0 + k, -900.0, 1000.0, -700.0]
            sensor.sense(y)
        a.append([*ahrs.sample().euler_rad, *ahrs.sample().omega_rad_s])
        d.append(depth.reading())
    return np.array(a), np.array(d)


def test_a_model_switched_off_does_not_shift_the_noise_of_the_others():
    on = {"pool.ahrs.source": "assumed", "pool.depth_sensor.source": "assumed"}
    both = build_nodes(ball(**on), ROBOT, np.random.default_rng(1))
    ahrs_only = build_nodes(ball(**on, **{"pool.depth_sensor.enabled": False}), ROBOT, np.random.default_rng(1))
    depth_only = build_nodes(ball(**on, **{"pool.ahrs.enabled": False}), ROBOT, np.random.default_rng(1))
    none = build_nodes(ball(), ROBOT, np.random.default_rng(1))
    (a_both, d_both), (a_ahrs, d_ahrs) = drive(both), drive(ahrs_only)
    (a_depth, d_depth), (a_none, d_none) = drive(depth_only), drive(none)
    assert np.array_equal(a_both, a_ahrs) and np.array_equal(d_both, d_depth)
    assert np.array_equal(a_depth, a_none) and np.array_equal(d_ahrs, d_none)
    assert not np.array_equal(a_both, a_none) and not np.array_equal(d_both, d_none)


def test_the_builders_attach_the_run_models_with_the_scenario_plant_and_step():
    s = ball(**{"pool.latency.source": "assumed", "pool.latency.latency_s": 0.03, "scenario.step_s": 0.005,
                "pool.depth_sensor.source": "assumed", "plant.sensor_x": 0.2})
    nodes = {node.node_id: node for node in build_nodes(s, ROBOT, np.random.default_rng(1))}
    assert nodes[ids.NodeId.AHRS].delay.steps == 6 and nodes[ids.NodeId.DEPTH].delay.steps == 6
    assert nodes[ids.NodeId.AHRS].pool is None and isinstance(nodes[ids.NodeId.DEPTH].pool, DepthPoolError)
    assert nodes[ids.NodeId.DEPTH].pool.r_x == 0.2
    assert isinstance(attach(quiet_ahrs(), pool_of(ahrs=Ahrs(source="a")), 1, 0.01, PLANT).pool, AhrsPoolError)
