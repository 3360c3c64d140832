"""The object of Table 1 in the pool: capture by distance, held where caught, settles when released."""
from __future__ import annotations

import math

import pytest

from bench.canbus.attitude import body_to_ned_matrix
from bench.pool.object import GraspObject
from bench.scenario.loader import Object

RHO, G = 998.0, 9.81


def ball(**changes) -> GraspObject:
    spec = dict(name="ball", mass_kg=0.121, volume_m3=0.000112, x_m=0.2, y_m=0.1, height_m=0.06,
                capture_radius_m=0.05)
    spec.update(changes)
    return GraspObject(Object(**spec), floor_depth_m=1.8, rho_kg_m3=RHO, g_mps2=G)


def test_rests_on_the_floor_with_its_net_weight():
    obj = ball()
    assert obj.position == [0.2, 0.1, pytest.approx(1.8 - 0.03)]
    assert obj.net_weight_N == pytest.approx((0.121 - RHO * 0.000112) * G)


def test_missed_when_the_gripper_is_out_of_reach():
    obj = ball()
    assert not obj.try_capture((0.2 + 0.06, 0.1, 1.77), (0, 0, 0.25), (0.0, 0.0, 0.0))
    assert not obj.held and obj.payload() is None


def test_caught_off_centre_is_held_where_it_was_caught():
    obj = ball()
    eta_1 = (0.2, 0.07, 1.77 - 0.25)         # gripper 3 cm to port of the ball's centre
    assert obj.try_capture((0.2, 0.07, 1.77), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0))
    p = obj.payload()
    assert p.mass_kg == 0.121 and p.volume_m3 == 0.000112
    assert p.position_b_m == pytest.approx((0.0, 0.03, 0.25))   # the lateral offset makes the roll offset
    obj.update(0.01, eta_1, (0.0, 0.0, 0.0))
    assert obj.position == pytest.approx([0.2, 0.1, 1.77])


def test_held_object_turns_with_the_robot():
    obj = ball(x_m=0.0, y_m=0.0)
    obj.try_capture((0.0, 0.0, 1.77), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0))
    obj.update(0.01, (1.0, 0.0, 1.0), (0.0, 0.3, 0.0))        # pitched nose up 0.3 rad
    assert obj.position == pytest.approx([1.0 + 0.25 * math.sin(0.3), 0.0, 1.0 + 0.25 * math.cos(0.3)])


def test_released_object_sinks_to_the_floor_and_stays():
    obj = ball(x_m=0.0, y_m=0.0)
    obj.try_capture((0.0, 0.0, 1.77), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0))
    obj.update(0.01, (0.0, 0.0, 0.5), (0.0, 0.0, 0.0))
    obj.release()
    depths = []
    for _ in range(20000):
        obj.update(0.01, (0.0, 0.0, 0.5), (0.0, 0.0, 0.0))
        depths.append(obj.position[2])
    assert all(b >= a for a, b in zip(depths, depths[1:]))       # sinks, never rises
    assert depths[-1] == pytest.approx(1.77)                      # and rests on the floor


def test_grasp_point_of_a_hanging_object_is_above_its_centre():
    plant = ball(name="plant", mass_kg=0.31, volume_m3=0.000221, height_m=0.5, hang_m=0.2, capture_radius_m=0.03)
    assert plant.grasp_point[2] == pytest.approx(1.8 - 0.25 - 0.2)
    assert plant.try_capture(tuple(plant.grasp_point), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0))
    assert plant.payload().position_b_m == pytest.approx((0.0, 0.0, 0.45))


def test_rotation_is_orthonormal_and_matches_eq_1():
    R = body_to_ned_matrix(0.1, -0.2, 0.7)
    for i in range(3):
        for j in range(3):
            dot = sum(R[k][i] * R[k][j] for k in range(3))
            assert dot == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)
    # (1) gives R_I^B; its first row is (c_psi c_theta, s_psi c_theta, -s_theta) = first column of R_B^I
    assert (R[0][0], R[1][0], R[2][0]) == pytest.approx((math.cos(0.7) * math.cos(-0.2), math.sin(0.7) * math.cos(-0.2),
                                                          -math.sin(-0.2)))
