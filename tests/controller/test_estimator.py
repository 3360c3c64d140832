"""Estimator: attitude, Euler rates, depth, vertical and angular acceleration, filters."""
import math

import numpy as np
import pytest

from bench import params
from bench.controller.estimator import (
    Estimator, EstimatorSettings, FilteredDerivative, LowPass, attitude_from_quaternion, down_axis, euler_rates,
)

PLANT = params.load().values("plant")


def R_IB(phi, theta, psi):
    """Eq. (1) of the paper, written out: inertial -> body."""
    c, s = math.cos, math.sin
    return np.array([
        [c(psi) * c(theta), s(psi) * c(theta), -s(theta)],
        [-s(psi) * c(phi) + c(psi) * s(theta) * s(phi), c(psi) * c(phi) + s(psi) * s(theta) * s(phi),
         s(phi) * c(theta)],
        [s(psi) * s(phi) + c(psi) * s(theta) * c(phi), -c(psi) * s(phi) + s(psi) * s(theta) * c(phi),
         c(phi) * c(theta)],
    ])


def T(phi, theta):
    """Eq. (2): Euler rates -> body rates."""
    c, s = math.cos, math.sin
    return np.array([[1, 0, -s(theta)], [0, c(phi), c(theta) * s(phi)], [0, -s(phi), c(theta) * c(phi)]])


def quaternion(phi, theta, psi):
    """(x, y, z, w) of q_z(psi) q_y(theta) q_x(phi)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


ATTITUDES = [(0.0, 0.0, 0.0), (0.3, -0.2, 1.0), (-0.5, 0.4, -2.8), (0.1, 1.2, 3.1)]


@pytest.mark.parametrize("eta2", ATTITUDES)
def test_quaternion_to_rotation_and_euler(eta2):
    # the test's own quaternion of the ZYX angles, read back by the controller's convention
    eta = attitude_from_quaternion(quaternion(*eta2))
    np.testing.assert_allclose(eta, eta2, atol=1e-12)
    np.testing.assert_allclose(down_axis(eta), R_IB(*eta2).T[2], atol=1e-12)   # third row of R_b^n


@pytest.mark.parametrize("eta2", ATTITUDES)
def test_euler_rates_invert_T(eta2):
    nu2 = np.array([0.2, -0.4, 0.7])
    np.testing.assert_allclose(T(eta2[0], eta2[1]) @ euler_rates(eta2, nu2), nu2, atol=1e-12)


@pytest.mark.parametrize("q", [(0, 0, 0, 0), (0, 0, math.nan, 1)])
def test_bad_quaternion_is_a_clear_error(q):
    with pytest.raises(ValueError, match="orientation_xyzw.*expected a finite non-zero quaternion"):
        attitude_from_quaternion(q)


def specific_force(eta2, a_ned):
    """What an accelerometer reads: R_I^B (a - g), NED with g = (0, 0, +g)."""
    return R_IB(*eta2) @ (np.asarray(a_ned) - np.array([0.0, 0.0, PLANT["g"]]))


def sensor_pressure(z, eta2):
    r_s = np.array([PLANT["sensor_x"], PLANT["sensor_y"], PLANT["sensor_z"]])
    depth_sensor = z + (R_IB(*eta2).T @ r_s)[2]
    return PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * depth_sensor


@pytest.mark.parametrize("eta2", ATTITUDES[:3])
@pytest.mark.parametrize("a_down", [0.0, 1.0, -0.7])
def test_vertical_acceleration_from_specific_force(eta2, a_down):
    est = Estimator(PLANT, EstimatorSettings(linear_accel_cutoff_hz=None))
    f = specific_force(eta2, [0.4, -0.3, a_down])          # horizontal acceleration must not leak in
    state = est.update(0.0, quaternion(*eta2), [0, 0, 0], f)
    assert state.x_ddot[0] == pytest.approx(a_down, abs=1e-12)
    np.testing.assert_allclose(state.x[1:], eta2, atol=1e-12)


def test_level_at_rest_reads_minus_g():
    est = Estimator(PLANT)
    state = est.update(0.0, (0, 0, 0, 1), [0, 0, 0], [0, 0, -PLANT["g"]])
    assert state.x_ddot[0] == 0.0


@pytest.mark.parametrize("eta2", ATTITUDES[:3])
def test_depth_of_body_origin_corrects_the_sensor_offset(eta2):
    est = Estimator(PLANT)
    est.pressure(sensor_pressure(1.3, eta2))
    state = est.update(0.0, quaternion(*eta2), [0, 0, 0], specific_force(eta2, [0, 0, 0]))
    assert state.x[0] == pytest.approx(1.3, abs=1e-9)


def test_no_pressure_yet_gives_unknown_depth():
    est = Estimator(PLANT)
    assert math.isnan(est.update(0.0, (0, 0, 0, 1), [0, 0, 0], [0, 0, -9.81]).x[0])


def fit_sine(t, y, omega):
    """Amplitude and phase of y ~ A sin(omega t + phase)."""
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (s, c, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return math.hypot(s, c), math.atan2(c, s)


@pytest.mark.parametrize("f_hz", [0.5, 2.0])
def test_filtered_derivative_of_sinusoid_gain_and_lag(f_hz):
    fc, dt, A = 5.0, 0.01, 0.3
    w, tau = 2 * math.pi * f_hz, 1 / (2 * math.pi * 5.0)
    d = FilteredDerivative(fc)
    t = np.arange(0, 10, dt)
    y = np.array([d.update(tk, A * math.sin(w * tk)) for tk in t])
    amp, phase = fit_sine(t[300:], y[300:], w)
    # continuous theory s/(tau s + 1): gain w/sqrt(1 + (w tau)^2), phase 90 deg - atan(w tau)
    assert amp == pytest.approx(A * w / math.hypot(1, w * tau), rel=5e-3)
    assert phase == pytest.approx(math.pi / 2 - math.atan(w * tau), abs=0.01)


def test_filtered_derivative_uses_the_timestamps():
    # irregular sampling of a ramp of slope 2: the derivative converges to 2 whatever dt
    d = FilteredDerivative(5.0)
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.002, 0.03, 400))
    y = [d.update(tk, 2.0 * tk) for tk in t]
    assert y[-1] == pytest.approx(2.0, rel=1e-9)
    assert d.update(t[-1], 99.0) == y[-1]                 # repeated timestamp: no step taken


def test_low_pass_step_response():
    lp = LowPass(1.0)
    lp.update(0.0, 0.0)
    tau = 1 / (2 * math.pi)
    y = [lp.update(0.01 * k, 1.0) for k in range(1, 101)]
    assert y[-1] == pytest.approx(1 - math.exp(-1.0 / tau), rel=1e-9)


def test_angular_acceleration_of_a_roll_oscillation():
    fc, dt, A, w = 5.0, 0.01, 0.2, 2 * math.pi * 0.5
    est = Estimator(PLANT, EstimatorSettings(angular_accel_cutoff_hz=fc))
    t = np.arange(0, 8, dt)
    acc = []
    for tk in t:
        phi, p = A * math.sin(w * tk), A * w * math.cos(w * tk)
        acc.append(est.update(tk, quaternion(phi, 0, 0), [p, 0, 0], specific_force((phi, 0, 0), [0, 0, 0])).x_ddot[1])
    amp, phase = fit_sine(t[300:], np.array(acc)[300:], w)
    tau = 1 / (2 * math.pi * fc)
    assert amp == pytest.approx(A * w**2 / math.hypot(1, w * tau), rel=5e-3)
    assert phase == pytest.approx(math.pi - math.atan(w * tau), abs=0.01)    # -A w^2 sin, lagged


def test_accel_aided_depth_rate_has_no_lag_and_plain_one_lags():
    dt, A, w = 0.01, 0.5, 2 * math.pi * 0.5
    t = np.arange(0, 8, dt)
    results = {}
    for aided in (True, False):
        est = Estimator(PLANT, EstimatorSettings(depth_rate_cutoff_hz=1.0, depth_rate_accel_aided=aided,
                                                 linear_accel_cutoff_hz=None))
        v = []
        for tk in t:
            z, a = 1.0 + A * math.sin(w * tk), -A * w * w * math.sin(w * tk)
            est.pressure(sensor_pressure(z, (0, 0, 0)))
            v.append(est.update(tk, (0, 0, 0, 1), [0, 0, 0], specific_force((0, 0, 0), [0, 0, a])).x_dot[0])
        results[aided] = fit_sine(t[300:], np.array(v)[300:], w)
    tau = 1 / (2 * math.pi * 1.0)
    amp, phase = results[True]
    # aided: the exact velocity A w cos(w t), lagging by less than one sample period
    assert amp == pytest.approx(A * w, rel=0.01) and phase == pytest.approx(math.pi / 2, abs=w * dt)
    amp, phase = results[False]
    assert amp == pytest.approx(A * w / math.hypot(1, w * tau), rel=0.01)
    assert phase == pytest.approx(math.pi / 2 - math.atan(w * tau), abs=0.02)


def test_pressure_glitches_are_rejected_but_a_persistent_change_is_believed():
    """Single-frame StaticPressure has no transfer CRC: a flipped bit must not move the depth."""
    from bench import params
    from bench.controller.estimator import Estimator

    plant = params.load().values("plant")
    est = Estimator(plant)
    p0 = plant["p_atm"] + plant["rho"] * plant["g"] * 1.0          # 1 m deep
    est.pressure(p0)
    with pytest.raises(ValueError, match="expected .* Pa \\(the surface to 300 m\\)"):
        est.pressure(2.1e24)
    with pytest.raises(ValueError, match="within"):
        est.pressure(p0 + 40_000.0)                                  # 4 m in one sample: a glitch
    est.pressure(p0 + 2_000.0)                                       # 0.2 m: believable
    jumped = p0 + 20_000.0
    for _ in range(Estimator.MAX_OUTLIERS):
        with pytest.raises(ValueError):
            est.pressure(jumped)
    est.pressure(jumped)                                             # it persisted: it is real
    est.pressure(jumped + 100.0)


def test_ahrs_glitches_are_rejected_before_any_filter_moves():
    """On CAN FD an ahrs.Solution is one frame, without a transfer CRC: a flipped bit must not steer."""
    from bench import params
    from bench.canbus.attitude import quaternion_xyzw_from_euler
    from bench.controller.estimator import Estimator

    est = Estimator(params.load().values("plant"))
    level = quaternion_xyzw_from_euler(0.0, 0.0, 0.3)
    still, weight = (0.0, 0.0, 0.0), (0.0, 0.0, -9.81)
    state = est.update(0.0, level, still, weight)
    with pytest.raises(ValueError, match="angular_velocity.*full scale"):
        est.update(0.01, level, (0.0, 65504.0, 0.0), weight)                  # an exponent bit of a float16
    with pytest.raises(ValueError, match="linear_acceleration.*full scale"):
        est.update(0.01, level, still, (0.0, 0.0, -2.0e3))
    flipped = (-level[0], level[1], -level[2], level[3])                       # two sign bits: psi -> -psi
    with pytest.raises(ValueError, match="turned 0.6 rad"):
        est.update(0.01, flipped, still, weight)
    assert est.update(0.01, quaternion_xyzw_from_euler(0.01, 0.0, 0.3), still, weight).x[1] == pytest.approx(
        0.01, abs=1e-9)
    turned = quaternion_xyzw_from_euler(0.0, 0.0, -0.3)
    for _ in range(Estimator.MAX_OUTLIERS):
        with pytest.raises(ValueError):
            est.update(0.02, turned, still, weight)
    assert est.update(0.02, turned, still, weight).x[3] == pytest.approx(-0.3, abs=1e-9)   # it persisted: real
    est.reset()
    assert est.update(0.5, level, still, weight).x[3] == pytest.approx(0.3, abs=1e-9)      # after an outage: anything
    assert state.x[3] == pytest.approx(0.3, abs=1e-9)
