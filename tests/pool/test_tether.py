"""[pool.tether]: the cables' pull grows with depth and speed, acts at the attachment point, and their
twist torque turns the robot about the vertical; through the FMU, a constant pull or twist moves the
depth or yaw equilibrium where the plant's own stiffness balances it."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.fmu import Plant
from bench.pool import Environment
from bench.pool.frames import Motion
from bench.pool.tether import TetherModel
from bench.scenario.pool.water import Tether
from support.pool import ESC, PLANT, outputs, scenario

H = 0.01


def model(**keys) -> TetherModel:
    return TetherModel(Tether(source="assumed", twist_std_Nm=0.0, **keys), PLANT, seed=1, h_s=H)


def test_the_weight_grows_with_the_depth_as_the_length_in_the_water():
    tether = model(lines=2, wet_weight_N_per_m=0.1, slack_m=1.0, attach_b_m=(0.0, 0.0, -0.1))
    for depth in (0.5, 1.0, 1.8):
        fx, fy, fz = tether.pull_n(Motion(outputs(z=depth)))
        assert (fx, fy) == (0.0, 0.0)
        assert fz == pytest.approx(2 * 0.1 * (depth - 0.1 + 1.0), rel=1e-12)     # n w (z_a + slack), down
    assert tether.pull_n(Motion(outputs(z=-0.5)))[2] == pytest.approx(2 * 0.1 * 1.0)  # out of the water: slack


def test_the_drag_grows_with_the_speed_squared_and_the_length_and_opposes_the_motion():
    tether = model(lines=2, diameter_m=0.008, drag_coefficient=1.2, wet_weight_N_per_m=0.0, slack_m=1.0)
    c = 0.5 * PLANT["rho"] * 1.2 * 2 * 0.008
    psi = 0.6                                            # heading: u along psi, v across

    def pull(u, v, depth):
        return np.array(tether.pull_n(Motion(outputs(z=depth, psi=psi, u=u, v=v))))

    slow, fast, deep = pull(0.1, 0.05, 1.0), pull(0.3, 0.15, 1.0), pull(0.3, 0.15, 1.8)
    assert np.linalg.norm(fast) == pytest.approx(9 * np.linalg.norm(slow), rel=1e-9)
    assert np.linalg.norm(deep) > np.linalg.norm(fast)
    v_n = np.array([0.3 * math.cos(psi) - 0.15 * math.sin(psi), 0.3 * math.sin(psi) + 0.15 * math.cos(psi)])
    length = 1.0 - 0.1 + 1.0
    np.testing.assert_allclose(fast[:2], -c * length * np.linalg.norm(v_n) * v_n, rtol=1e-12)
    assert fast[2] == 0.0 and pull(0.0, 0.0, 1.0).tolist() == [0.0, 0.0, 0.0]


def test_the_pull_acts_at_the_attachment_point_and_the_twist_about_the_vertical():
    r = (0.05, -0.02, -0.1)
    tether = model(attach_b_m=r, twist_bias_Nm=0.03)
    m = Motion(outputs(z=1.2, phi=0.2, theta=-0.15, psi=1.0, u=0.2, w=0.05))
    acc = [0.0] * 6
    tether.add(0.0, H, m, acc)
    F_n = np.array(tether.pull_n(m))
    R = np.array(m.R).reshape(3, 3)                                      # R_I^B of (1)
    np.testing.assert_allclose(acc[:3], F_n, rtol=1e-12)
    twist_b = R @ np.array([0.0, 0.0, 0.03])
    np.testing.assert_allclose(acc[3:], np.cross(r, R @ F_n) + twist_b, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(R.T @ twist_b, [0.0, 0.0, 0.03], atol=1e-15)    # (0, 0, tau) in {n}


def test_the_twist_varies_slowly_about_its_bias():
    tether = TetherModel(Tether(source="assumed", twist_bias_Nm=0.05, twist_std_Nm=0.02, twist_time_s=30.0),
                         PLANT, seed=3, h_s=H)
    m = Motion(outputs(z=1.0))
    series = []
    for _ in range(200_000):                                              # 2000 s
        tether.add(0.0, H, m, [0.0] * 6)
        series.append(tether.twist_Nm)
    series = np.array(series)
    assert series.mean() == pytest.approx(0.05, abs=0.012)               # 33 correlation times
    assert series.std() == pytest.approx(0.02, rel=0.25)
    assert np.abs(np.diff(series)).max() < 0.02 * 6 * math.sqrt(2 * H / 30.0)   # no jumps: slowly varying


def run_with_pool(plant: Plant, env: Environment, seconds: float) -> None:
    for k in range(round(seconds / H)):
        plant.set_disturbance(*env.step(k * H, H, plant.output_values()))
        plant.do_step(H)


def test_a_constant_twist_moves_the_yaw_equilibrium_by_M_over_K(fmu_path):
    """The FMU's tether spring tether_k is the twist stiffness; a twist bias M turns the robot to M / k."""
    k, bias = 0.4, 0.06
    s = scenario(pool={"tether": {"twist_bias_Nm": bias, "twist_std_Nm": 0.0, "wet_weight_N_per_m": 0.0,
                                  "drag_coefficient": 0.0}})
    env = Environment(s, PLANT, ESC)
    neutral = {"volume": PLANT["m"] / PLANT["rho"], "floor_depth": 1000.0, "tether_k": k, "tether_bias": 0.0}
    with Plant(fmu_path, neutral, {"z": 1.0}) as plant:
        run_with_pool(plant, env, 120.0)
        assert plant.outputs.psi == pytest.approx(bias / k, rel=1e-3)


def test_a_constant_pull_moves_the_float_line_to_where_the_buoyancy_balances_it(fmu_path):
    """Floating at the surface ((rho V - m) g = +0.5 N), the hull's buoyancy B s(z) has the stiffness
    K = B s'(z) at the water line; the cables' weight n w slack (the attachment is out of the water)
    sinks the float line to s(z) B = W + F, about F / K deeper."""
    w, slack = 0.1, 1.0
    s = scenario(pool={"tether": {"wet_weight_N_per_m": w, "slack_m": slack, "attach_b_m": [0.0, 0.0, -0.2],
                                  "twist_std_Nm": 0.0}})
    env = Environment(s, PLANT, ESC)
    height, B, W = PLANT["height"], PLANT["rho"] * PLANT["volume"] * PLANT["g"], PLANT["m"] * PLANT["g"]

    def waterline(force):                          # s(z) = 3 a^2 - 2 a^3, a = z / height + 1/2 (the FMU's)
        lo, hi = -height / 2, height / 2
        for _ in range(80):
            mid = (lo + hi) / 2
            a = mid / height + 0.5
            lo, hi = (mid, hi) if (3 * a * a - 2 * a ** 3) * B < W + force else (lo, mid)
        return (lo + hi) / 2

    F = 2 * w * slack
    with Plant(fmu_path, {}, {"z": waterline(0.0)}) as plant:
        run_with_pool(plant, env, 60.0)
        z = plant.outputs.z
    assert z == pytest.approx(waterline(F), abs=2e-5)
    z0 = waterline(0.0)
    a0 = z0 / height + 0.5
    K = B * 6 * a0 * (1 - a0) / height                                       # N/m at the float line
    assert z - z0 == pytest.approx(F / K, rel=0.3)                         # the linear estimate
    assert z - z0 > 0.002                                                   # it did sink (2.5 mm)
