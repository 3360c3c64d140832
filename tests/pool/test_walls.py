"""[pool.walls]: the pool's walls push a robot that reaches them back inside, never pull, and leave
one that stays inside alone."""
from __future__ import annotations

import pytest

from bench.pool import Environment
from bench.pool.frames import Motion
from bench.pool.walls import WallsModel, push_N
from bench.scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M, load
from bench.scenario.pool.water import Walls
from bench.scenario.resolve import resolve_scenario
from support.pool import ESC, PLANT, outputs, scenario

H = 0.01
SPEC = Walls(source="assumed: test", hull_radius_m=0.25, stiffness_N_per_m=200.0, damping_N_s_per_m=80.0)


def force(model: WallsModel, **motion) -> list[float]:
    acc = [0.0] * 6
    model.add(0.0, H, Motion(outputs(z=1.0, **motion)), acc)
    return acc


def test_inside_the_pool_the_walls_add_nothing():
    model = WallsModel(SPEC, PLANT, 1, H)
    for x, y in ((0.0, 0.0), (1.74, 0.0), (-1.75, 0.74), (1.75, -0.75)):
        assert force(model, x=x, y=y, u=0.3, v=-0.3) == [0.0] * 6
    assert model.contact_s == 0.0


def test_at_rest_past_the_line_the_push_is_the_spring_s_and_it_points_inside():
    model = WallsModel(SPEC, PLANT, 1, H)
    inner_x, inner_y = POOL_LENGTH_M / 2 - 0.25, POOL_WIDTH_M / 2 - 0.25
    assert force(model, x=inner_x + 0.01) == pytest.approx([-2.0, 0, 0, 0, 0, 0])      # 200 N/m x 1 cm
    assert force(model, x=-inner_x - 0.02) == pytest.approx([4.0, 0, 0, 0, 0, 0])
    assert force(model, y=inner_y + 0.005)[1] == pytest.approx(-1.0)
    corner = force(model, x=inner_x + 0.01, y=-inner_y - 0.01)                            # two walls at once
    assert corner[:2] == pytest.approx([-2.0, 2.0]) and corner[2:] == [0.0] * 4          # horizontal, no moment
    assert model.contact_s == pytest.approx(4 * H)


def test_the_damper_brakes_the_way_in_and_never_pulls_on_the_way_out():
    k, c = 200.0, 80.0
    assert push_N(1.01, 0.1, 1.0, k, c) == pytest.approx(-(2.0 + 8.0))        # going in: spring and damper
    assert push_N(1.01, -0.01, 1.0, k, c) == pytest.approx(-(2.0 - 0.8))      # coming out slowly: less
    assert push_N(1.01, -0.5, 1.0, k, c) == 0.0                               # coming out fast: no pull
    assert push_N(-1.01, 0.5, 1.0, k, c) == 0.0 and push_N(-1.01, -0.1, 1.0, k, c) == pytest.approx(10.0)


def test_the_velocity_is_the_robot_s_in_the_pool_frame():
    """eta_1' of (4): a robot turned by 90 degrees that moves along its x goes along {n} y."""
    model = WallsModel(SPEC, PLANT, 1, H)
    inner_y = POOL_WIDTH_M / 2 - 0.25
    assert force(model, y=inner_y + 0.01, psi=1.5707963267948966, u=0.1)[1] == pytest.approx(-(2.0 + 8.0))


def drive(model: WallsModel, x: float, u: float, applied_N: float, steps: int = 6000) -> tuple[float, float, float]:
    """A point of the robot's 9 kg in surge pushed by ``applied_N`` along {n} x, stepped as the
    co-simulation holds forces: (x, u, the deepest penetration) at the end."""
    mass, inner, deepest = PLANT["m"] + PLANT["X_udot"], POOL_LENGTH_M / 2 - 0.25, 0.0
    for _ in range(steps):
        u += (applied_N + force(model, x=x, u=u)[0]) / mass * H
        x += u * H
        deepest = max(deepest, x - inner)
    return x - inner, u, deepest


def test_a_robot_driven_into_a_wall_stops_where_the_spring_holds_the_force():
    """A constant 1 N toward the wall: at rest 1 / k past the contact line, not through the wall."""
    depth, u, deepest = drive(WallsModel(SPEC, PLANT, 1, H), x=POOL_LENGTH_M / 2 - 0.25, u=0.0, applied_N=1.0)
    assert depth == pytest.approx(1.0 / 200.0, rel=1e-3) and abs(u) < 1e-6
    assert deepest < 1.1 * depth                                       # near critical damping: no overshoot to speak of


def test_a_robot_that_hits_a_wall_bounces_off_no_faster_than_it_came():
    """Hitting it at 0.2 m/s, no force after: the guard sinks at most v0 / (omega e) (critical damping),
    and the robot leaves slower than it came (the damper took energy)."""
    mass = PLANT["m"] + PLANT["X_udot"]
    omega = (200.0 / mass) ** 0.5
    depth, u, deepest = drive(WallsModel(SPEC, PLANT, 1, H), x=POOL_LENGTH_M / 2 - 0.25, u=0.2, applied_N=0.0,
                              steps=300)
    assert 0.5 * 0.2 / (omega * 2.718281828) < deepest < 1.2 * 0.2 / (omega * 2.718281828)
    assert depth < 0.0 and -0.2 < u < 0.0                              # out again, moving away, slower


def test_the_shipped_procedures_declare_the_walls_and_the_run_counts_the_contact():
    for name in ("ball", "bottle", "plant"):
        s = load(resolve_scenario(name))
        assert isinstance(s.pool.get("walls"), Walls), name
        assert load(resolve_scenario(name), overrides={"scenario.profile": "ideal"}).pool.get("walls") is None
    env = Environment(scenario(pool={"walls": {}}), PLANT, ESC)
    env.attach([])
    env.step(0.0, H, outputs(x=1.9, z=1.0))
    assert env.counters() == {"wall_contact_s": pytest.approx(H)}
