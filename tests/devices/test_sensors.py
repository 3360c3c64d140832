"""Emulated IMU/AHRS and depth sensor: conventions, noise statistics with a seed, exact repeatability."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench import params
from bench.canbus import codec, ids
from bench.canbus.attitude import body_to_ned_matrix, euler_from_quaternion_xyzw, quaternion_xyzw_from_euler
from bench.canbus.ids import DataTypeId
from bench.devices.sensors import DepthSensorModel, ImuAhrsModel, specific_force_body

SENSORS = params.load().values("sensors")
PLANT = params.load().values("plant")
G = PLANT["g"]


def quaternion_matrix(x, y, z, w):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


# ---------------------------------------------------------------------- conventions
@pytest.mark.parametrize("euler", [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-1.0, 0.5, -2.5), (0.1, 1.2, 3.0)])
def test_quaternion_is_the_ned_to_body_rotation_of_eq_1(euler):
    q = quaternion_xyzw_from_euler(*euler)
    assert math.isclose(sum(c * c for c in q), 1.0)
    r_bi = quaternion_matrix(*q)                                        # body -> NED
    assert np.allclose(r_bi, np.array(body_to_ned_matrix(*euler)))
    assert euler_from_quaternion_xyzw(q) == pytest.approx(euler)


def test_known_quaternions():
    assert quaternion_xyzw_from_euler(0, 0, math.pi / 2) == pytest.approx((0, 0, math.sqrt(0.5), math.sqrt(0.5)))
    assert quaternion_xyzw_from_euler(math.pi / 2, 0, 0) == pytest.approx((math.sqrt(0.5), 0, 0, math.sqrt(0.5)))
    with pytest.raises(ValueError, match="zero quaternion"):
        euler_from_quaternion_xyzw((0, 0, 0, 0))


def test_specific_force_sign():
    assert specific_force_body([0, 0, 0], [0, 0, 0], G) == pytest.approx([0, 0, -G])        # at rest, z down
    assert specific_force_body([0, 0, 0], [math.pi / 2, 0, 0], G) == pytest.approx([0, -G, 0], abs=1e-12)
    assert specific_force_body([0, 0, G], [0, 0, 0], G) == pytest.approx([0, 0, 0])          # free fall
    assert specific_force_body([1.0, 0, 0], [0, 0, math.pi / 2], G) == pytest.approx([0, -1.0, -G], abs=1e-12)


# ---------------------------------------------------------------------- AHRS
def ahrs(seed: int, rate_hz: float = 100.0, **overrides) -> ImuAhrsModel:
    model = ImuAhrsModel({**SENSORS, **overrides}, np.random.default_rng(seed), rate_hz)
    model.set_truth([0.1, -0.05, 1.0], [0.01, 0.02, -0.03], [0.0, 0.0, -G])
    return model


def test_ahrs_noise_statistics_match_the_densities():
    n, rate = 20000, 100.0
    model = ahrs(1, rate, gyro_bias=0.001)
    samples = [model.sample() for _ in range(n)]
    omega = np.array([s.omega_rad_s for s in samples])
    force = np.array([s.specific_force_m_s2 for s in samples])
    euler = np.array([s.euler_rad for s in samples])
    gyro_sigma = SENSORS["gyro_noise_density"] * math.sqrt(rate)          # about 8.7e-4 rad/s at 100 Hz
    accel_sigma = SENSORS["accel_noise_density"] * math.sqrt(rate)
    assert omega.std(axis=0) == pytest.approx([gyro_sigma] * 3, rel=0.03)
    assert force.std(axis=0) == pytest.approx([accel_sigma] * 3, rel=0.03)
    assert euler.std(axis=0) == pytest.approx([SENSORS["attitude_noise"]] * 3, rel=0.03)
    assert omega.mean(axis=0) == pytest.approx(np.array([0.01, 0.02, -0.03]) + 0.001, abs=4 * gyro_sigma / math.sqrt(n))
    assert force.mean(axis=0) == pytest.approx([0, 0, -G], abs=4 * accel_sigma / math.sqrt(n))
    assert np.abs(np.corrcoef(omega[:-1, 0], omega[1:, 0])[0, 1]) < 0.03    # white


def test_ahrs_noise_grows_with_the_rate():
    slow_model, fast_model = ahrs(2, 25.0), ahrs(2, 400.0)
    slow = np.array([slow_model.sample().omega_rad_s for _ in range(5000)]).std(axis=0)
    fast = np.array([fast_model.sample().omega_rad_s for _ in range(5000)]).std(axis=0)
    assert fast / slow == pytest.approx([4.0] * 3, rel=0.06)


def test_ahrs_solution_message():
    model = ahrs(3)
    payload = model.solution(12.34)
    assert codec.get_dronecan_data_type(payload).default_dtid == DataTypeId.AHRS_SOLUTION
    assert payload.timestamp.usec == 12_340_000
    phi, theta, psi = euler_from_quaternion_xyzw(list(payload.orientation_xyzw))
    assert (phi, theta, psi) == pytest.approx((0.1, -0.05, 1.0), abs=0.01)
    assert list(payload.angular_velocity) == pytest.approx([0.01, 0.02, -0.03], abs=0.005)
    assert list(payload.linear_acceleration) == pytest.approx([0, 0, -G], abs=0.2)
    (frames,) = [codec.encode(payload, source_node_id=ids.NodeId.AHRS, transfer_id=0, priority=8)]
    assert len(frames) == 5


def test_ahrs_repeats_exactly_with_the_same_seed():
    def run(seed):
        model = ahrs(seed)
        out = []
        for k in range(50):
            out += [codec.payload_bytes(m.payload) for m in model.samples(k * 0.01)]
        return out
    assert run(42) == run(42)
    assert run(42) != run(43)
    assert len(run(42)) == 50 + 1                                          # 100 Hz + one NodeStatus


def test_ahrs_rate_is_configurable():
    model = ahrs(0, rate_hz=50.0)
    due = [model.due(k * 0.01) for k in range(100)]
    assert sum(due) == 50 and due[:4] == [True, False, True, False]


# ---------------------------------------------------------------------- depth
def depth_sensor(seed: int, rate_hz: float = 50.0) -> DepthSensorModel:
    return DepthSensorModel(SENSORS, np.random.default_rng(seed), rate_hz)


def test_depth_readings_are_quantised_and_noisy():
    sensor = depth_sensor(4)
    truth = PLANT["p_atm"] + PLANT["rho"] * G * 1.234
    sensor.set_truth(truth)
    readings = np.array([sensor.reading() for _ in range(20000)])
    res = SENSORS["depth_resolution"]
    assert np.allclose(readings / res, np.round(readings / res))            # 0.2 mbar steps
    assert readings.mean() == pytest.approx(truth, abs=1.0)
    expected_sigma = math.sqrt(SENSORS["depth_noise"] ** 2 + res**2 / 12)
    assert readings.std() == pytest.approx(expected_sigma, rel=0.05)


def test_depth_message_and_repeatability():
    a, b = depth_sensor(9), depth_sensor(9)
    for sensor in (a, b):
        sensor.set_truth(111_000.0)
    msgs_a = [codec.payload_bytes(a.static_pressure()) for _ in range(20)]
    msgs_b = [codec.payload_bytes(b.static_pressure()) for _ in range(20)]
    assert msgs_a == msgs_b
    payload = a.static_pressure()
    assert abs(payload.static_pressure - 111_000.0) < 6 * SENSORS["depth_noise"]
    assert payload.static_pressure_variance == pytest.approx(a.variance_Pa2, rel=1e-3)
    assert a.node_id == ids.NodeId.DEPTH


def test_depth_rate_on_simulated_time():
    sensor = depth_sensor(0, rate_hz=20.0)
    kinds = []
    for k in range(100):
        kinds += [codec.get_dronecan_data_type(m.payload).default_dtid for m in sensor.samples(k * 0.01)]
    assert kinds.count(DataTypeId.STATIC_PRESSURE) == 20 and kinds.count(DataTypeId.NODE_STATUS) == 1
