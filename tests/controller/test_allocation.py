"""Allocation: B(alpha) rows, exact inverse, saturation priorities, thrust -> RawCommand."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from bench import params
from bench.canbus.ids import RAW_COMMAND_FULL_SCALE
from bench import t200
from bench.controller.allocation import Allocator, Saturation, ThrustCurve, allocation_rows

ROBOT = params.load()
PLANT, ESC = ROBOT.values("plant"), ROBOT.values("esc")


def B_full(alpha, xb, yb):
    """Eq. (15) written out."""
    s, c = math.sin(alpha), math.cos(alpha)
    return np.array([
        [-s, s, s, -s],
        [0, 0, 0, 0],
        [c, c, c, c],
        [-c * yb, -c * yb, c * yb, c * yb],
        [c * xb, -c * xb, -c * xb, c * xb],
        [s * yb, -s * yb, s * yb, -s * yb],
    ])


@pytest.fixture(scope="module")
def curve():
    return ThrustCurve(PLANT, ESC)


@pytest.fixture(scope="module")
def allocator(curve):
    return Allocator(allocation_rows(PLANT["alpha"], PLANT["x_bar"], PLANT["y_bar"]), curve.limits_n)


def test_rows_are_Z_K_M_N_of_B():
    B = B_full(PLANT["alpha"], PLANT["x_bar"], PLANT["y_bar"])
    np.testing.assert_array_equal(allocation_rows(PLANT["alpha"], PLANT["x_bar"], PLANT["y_bar"]), B[2:])


def test_thrust_limits_from_the_T200_curve(curve):
    f_rev, f_fwd = curve.limits_n
    assert f_fwd == pytest.approx(PLANT["K_f"] * ESC["n_max"] ** 2)
    assert f_rev == pytest.approx(PLANT["K_r"] * (ESC["reverse_gain"] * ESC["n_max"]) ** 2)


wrench_strategy = st.tuples(
    st.floats(-60, 60), st.floats(-5, 5), st.floats(-5, 5), st.floats(-0.4, 0.4)
)


@settings(max_examples=200, deadline=None)
@given(wrench_strategy)
def test_inverse_reproduces_feasible_wrenches(allocator, w):
    result = allocator.allocate(w)
    B = B_full(PLANT["alpha"], PLANT["x_bar"], PLANT["y_bar"])
    if result.saturation == Saturation.NONE:
        np.testing.assert_allclose(B[2:] @ result.thrust, w, atol=1e-9)
        np.testing.assert_allclose(result.wrench, w, atol=1e-12)
    thrust = np.asarray(result.thrust)
    assert np.all(thrust <= allocator.upper + 1e-9) and np.all(thrust >= allocator.lower - 1e-9)
    assert B[1] @ result.thrust == pytest.approx(0.0, abs=1e-12)          # no sway force ever


def test_small_wrenches_are_never_saturated(allocator):
    rng = np.random.default_rng(7)
    for w in rng.uniform([-40, -4, -4, -0.3], [40, 4, 4, 0.3], size=(500, 4)):
        result = allocator.allocate(w)
        assert result.saturation == Saturation.NONE
        np.testing.assert_allclose(allocator.rows @ result.thrust, w, atol=1e-9)


def test_yaw_is_given_up_first(allocator):
    w = np.array([120.0, 3.0, -2.0, 1.5])       # heavy heave plus a yaw torque the thrusters cannot add
    result = allocator.allocate(w)
    assert result.saturation == Saturation.YAW
    np.testing.assert_allclose(result.wrench[:3], w[:3], atol=1e-9)    # depth and attitude kept exactly
    assert 0.0 <= result.wrench[3] < w[3]
    np.testing.assert_allclose(allocator.rows @ result.thrust, result.wrench, atol=1e-9)
    # the largest yaw that fits: one thruster sits on its limit
    at_limit = np.isclose(result.thrust, allocator.upper) | np.isclose(result.thrust, allocator.lower)
    assert at_limit.any()


def test_infeasible_attitude_is_scaled_with_direction_kept(allocator):
    w = np.array([300.0, 10.0, 0.0, 0.5])
    result = allocator.allocate(w)
    assert result.saturation == Saturation.ATTITUDE
    assert result.wrench[3] == 0.0
    scale = result.wrench[0] / w[0]
    assert 0 < scale < 1
    np.testing.assert_allclose(result.wrench[:3], scale * w[:3], atol=1e-9)
    np.testing.assert_allclose(allocator.rows @ result.thrust, result.wrench, atol=1e-9)
    assert np.all(np.asarray(result.thrust) <= allocator.upper + 1e-9)


def test_bad_wrench_is_a_clear_error(allocator):
    with pytest.raises(ValueError, match="wrench"):
        allocator.allocate([1.0, math.nan, 0, 0])


@pytest.mark.parametrize("thrust", [0.05, 1.0, 10.0, 40.0, -0.05, -3.0, -30.0])
def test_raw_command_gives_the_thrust(curve, thrust):
    (raw,) = curve.raw([thrust])
    assert abs(raw) <= RAW_COMMAND_FULL_SCALE and math.copysign(1, raw) == math.copysign(1, thrust)
    rpm = t200.rpm_from_command(t200.unity_from_raw(raw), ESC)
    K = PLANT["K_f"] if rpm >= 0 else PLANT["K_r"]
    achieved = K * rpm * abs(rpm)
    # within one command step (1/8191 of full scale) of the requested rotor speed
    n_step = ESC["n_max"] / (1 - ESC["deadband"]) / RAW_COMMAND_FULL_SCALE
    assert abs(rpm - curve.rpm(thrust)) <= n_step
    assert achieved == pytest.approx(thrust, rel=0.05, abs=2 * K * n_step * abs(rpm) + 1e-3)


def test_zero_thrust_is_zero_command_and_full_thrust_is_full_scale(curve):
    assert curve.raw([0.0, curve.limits_n[1], -curve.limits_n[0], 1.0])[:3] == (
        0, RAW_COMMAND_FULL_SCALE, -RAW_COMMAND_FULL_SCALE)
