"""[pool.mass]: the leftward centre of mass (Sec. 7.2) rolls the robot to port, and the object held left
of the fingers' centre adds its net weight's roll moment after the grasp."""
from __future__ import annotations

import math

import pytest

from bench.pool.object import GraspObject
from bench.fmu import Payload, Plant
from bench.pool import Environment
from support.fmu import col, neutral, run
from support.pool import ESC, PLANT, outputs, scenario


def test_the_offsets_reach_the_fmu_parameters_and_the_held_object():
    s = scenario("bottle", pool={"mass": {"com_x_m": 0.002, "com_y_m": -0.003, "payload_y_m": -0.03}},
                 **{"plant.r_com_y": 0.001})
    plant = {**PLANT, **s.plant}
    env = Environment(s, plant, ESC)
    assert env.plant_parameters(plant) == pytest.approx({"r_com_x": 0.002, "r_com_y": 0.001 - 0.003,
                                                         "volume": plant["volume"]})   # no trim declared
    obj = GraspObject(s.object, plant["floor_depth"], plant["rho"], plant["g"])
    assert obj.try_capture(tuple(obj.grasp_point), (0.0, 0.0, 0.25), (0.0, 0.0, 0.0))
    rigid = obj.offset_b
    env.hold(obj, outputs(z=1.5))
    assert obj.offset_b == pytest.approx((rigid[0], rigid[1] - 0.03, rigid[2]))
    assert obj.payload().position_b_m == obj.offset_b                         # what the FMU gets
    off = Environment(scenario("bottle", pool={"mass": {"enabled": False}}), plant, ESC)
    assert off.plant_parameters(plant) == {}


def test_a_leftward_centre_of_mass_gives_a_negative_roll_of_atan_y_over_z(fmu_path):
    """Passive robot: it settles where the centre of mass is under the centre of buoyancy,
    tan(phi) = r_com_y / r_com_z (y starboard, so leftward is a roll to port, negative)."""
    env = Environment(scenario(pool={"mass": {"com_y_m": -0.001}}), PLANT, ESC)
    with Plant(fmu_path, {**neutral(), **env.plant_parameters(PLANT)}, {"z": 1.0}) as plant:
        run(plant, 120.0)                                       # roll decays in ~8 s
        assert plant.outputs.phi == pytest.approx(math.atan(-0.001 / PLANT["r_com_z"]), rel=1e-3)


def test_a_forward_centre_of_mass_gives_a_nose_down_pitch_of_atan_x_over_z(fmu_path):
    """The bottle test's trim (com_x_m forward): the passive robot settles nose down (negative pitch),
    tan(theta) = -r_com_x / r_com_z, and not in roll."""
    env = Environment(scenario(pool={"mass": {"com_x_m": 0.001, "com_y_m": 0.0}}), PLANT, ESC)
    with Plant(fmu_path, {**neutral(), **env.plant_parameters(PLANT)}, {"z": 1.0}) as plant:
        run(plant, 120.0)
        assert plant.outputs.theta == pytest.approx(math.atan(-0.001 / PLANT["r_com_z"]), rel=1e-3)
        assert plant.outputs.phi == pytest.approx(0.0, abs=1e-9)


def test_the_object_held_left_of_the_fingers_rolls_the_robot_further_to_port(fmu_path):
    """The bottle's net weight (m - rho V) g at y = payload_y_m below the robot: roll where the moments of
    the robot's and the object's weights balance (moment balance about the body origin, level yaw)."""
    s = scenario("bottle", pool={"mass": {"com_y_m": 0.0, "payload_y_m": -0.02}})
    spec = s.object
    m, W_net = PLANT["m"], (spec.mass_kg - PLANT["rho"] * spec.volume_m3) * PLANT["g"]
    z_p = PLANT["gripper_z"] + spec.hang_m

    def settled_roll(y_p: float) -> float:
        with Plant(fmu_path, neutral(), {"z": 1.0}) as plant:
            plant.set_payload(Payload(spec.mass_kg, spec.volume_m3, (0.0, y_p, z_p), spec.added_mass_kg, 0.0))
            run(plant, 60.0)
            return plant.outputs.phi

    centred, left = settled_roll(0.0), settled_roll(-0.02)
    assert centred == pytest.approx(0.0, abs=1e-9)
    # m g (y_c cos - z_g sin) + W_net (y_p cos - z_p sin) = 0 with y_c = 0: tan(phi) = W_net y_p / (m g z_g + W_net z_p)
    expected = math.atan(W_net * -0.02 / (m * PLANT["g"] * PLANT["r_com_z"] + W_net * z_p))
    assert left == pytest.approx(expected, rel=1e-3) and left < -1e-3


def test_the_trim_adds_its_buoyancy_to_the_robot_it_rises_at_the_speed_where_drag_takes_it(fmu_path):
    """[pool.mass].buoyancy_N = +2 N on a neutral robot: the volume grows by 2 / (rho g), and the passive
    robot rises at the terminal speed where the heave drag (11) balances it, K_lw w + K_qw w^2 = 2 N
    (w < 0: up)."""
    trim = 2.0
    env = Environment(scenario(pool={"mass": {"com_y_m": 0.0, "buoyancy_N": trim}}), PLANT, ESC)
    params = {**neutral(), **env.plant_parameters({**PLANT, **neutral()})}
    assert (params["volume"] - neutral()["volume"]) * PLANT["rho"] * PLANT["g"] == pytest.approx(trim)
    with Plant(fmu_path, params, {"z": 20.0}) as plant:           # deep: 30 s of rising stay under water
        rows = run(plant, 30.0)
    w = -col(rows, "w")[-1]                                       # up, m/s
    k_l, k_q = PLANT["K_lw"], PLANT["K_qw"]
    assert w == pytest.approx((-k_l + math.sqrt(k_l ** 2 + 4 * k_q * trim)) / (2 * k_q), rel=1e-2)
