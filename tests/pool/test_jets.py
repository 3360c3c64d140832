"""[pool.jets]: a held object under a thruster that pushes the robot up takes a share of its jet, and
the robot loses that share of the thruster's thrust (a thrust deduction)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.pool import Environment
from bench.pool.frames import Motion
from bench.pool.jets import JetsModel, overlap_area_m2
from bench.scenario.loader import Object, load
from bench.scenario.pool.water import Jets
from bench.scenario.resolve import resolve_scenario
from bench.twin import allocation
from support.pool import ESC, PLANT, outputs, scenario

H = 0.01

B = allocation(PLANT["alpha"], PLANT["x_bar"], PLANT["y_bar"])
XB, YB = PLANT["x_bar"], PLANT["y_bar"]


def plant(width_m: float = 0.4) -> Object:
    return Object(name="plant", mass_kg=0.31, volume_m3=0.000221, x_m=0.0, y_m=0.0, width_m=width_m)


class Held:
    def __init__(self, x: float = 0.0, y: float = 0.0):
        self.offset_b = (x, y, 0.45)


def lost(model: JetsModel, thrusts, **motion) -> np.ndarray:
    """The generalised force the model adds (F in {b}, N; M in {b}, N m) for these four thrusts (N)."""
    m = Motion(outputs(z=1.0, **motion, **{f"thrust{i + 1}": F for i, F in enumerate(thrusts)}))
    acc = [0.0] * 6
    model.add(0.0, 0.01, m, acc)
    return np.array([*m.to_b(acc[:3]), *acc[3:]])


def test_overlap_of_two_discs_m2():
    assert overlap_area_m2(0.5, 0.1, 0.2) == 0.0                                   # apart
    assert overlap_area_m2(0.05, 0.06, 0.2) == pytest.approx(math.pi * 0.06 ** 2)    # the jet inside the object
    assert overlap_area_m2(0.0, 0.3, 0.2) == pytest.approx(math.pi * 0.2 ** 2)       # the object inside the jet
    r = 0.1                                                                          # lens of two equal discs d = r
    assert overlap_area_m2(r, r, r) == pytest.approx((2 * math.pi / 3 - math.sqrt(3) / 2) * r * r)
    # continuous where the cases meet
    assert overlap_area_m2(0.14 + 1e-9, 0.06, 0.2) == pytest.approx(math.pi * 0.06 ** 2, rel=1e-6)
    assert overlap_area_m2(0.26 - 1e-9, 0.06, 0.2) == pytest.approx(0.0, abs=1e-9)


def test_an_object_wide_enough_to_cover_every_jet_takes_its_share_of_the_upward_thrust():
    """All four jets inside the object: the robot loses exactly a of each thrust that pushes it up
    (B_3i F_i < 0), its moment too (the same column of (15))."""
    model = JetsModel(Jets(source="assumed", absorbed_fraction=0.4, jet_radius_m=0.05), plant(width_m=2.0), PLANT)
    model.hold(Held())
    up = [-5.0, -3.0, -4.0, -6.0]
    np.testing.assert_allclose(lost(model, up), -0.4 * B @ np.array(up), atol=1e-12)
    assert lost(model, up)[2] == pytest.approx(0.4 * 18.0 * math.cos(PLANT["alpha"]))   # down, N: lift lost
    assert np.all(lost(model, [5.0, 3.0, 4.0, 6.0]) == 0.0)       # pushing down, the jets blow away from it
    mixed = [-5.0, 3.0, -4.0, 6.0]                                # only the thrusters pushing up lose
    np.testing.assert_allclose(lost(model, mixed), -0.4 * B @ np.array([-5.0, 0.0, -4.0, 0.0]), atol=1e-12)


def test_nothing_before_the_grasp_or_after_the_release():
    model = JetsModel(Jets(source="assumed"), plant(), PLANT)
    assert np.all(lost(model, [-5.0] * 4) == 0.0)
    model.hold(Held())
    assert lost(model, [-5.0] * 4)[2] > 0.5
    model.release()
    assert np.all(lost(model, [-5.0] * 4) == 0.0)


def test_the_share_follows_the_overlap_and_an_off_centre_object_rolls_the_robot_toward_it():
    """The plant of Table 1 (0.4 m across) centred under the gripper covers 55 % of each 6 cm jet
    (thrusters 0.19 m from the centre); held to port, it covers the port jets (1, 2) more, and the lift
    they lose there rolls the robot to port (negative roll, {b} y starboard)."""
    a = 0.5
    model = JetsModel(Jets(source="assumed", absorbed_fraction=a, jet_radius_m=0.06), plant(), PLANT)
    model.hold(Held())
    np.testing.assert_allclose(model.thrusters_b, [(-XB, -YB), (XB, -YB), (XB, YB), (-XB, YB)])   # (15)'s arms
    d = math.hypot(XB, YB)
    share = a * overlap_area_m2(d, 0.06, 0.2) / (math.pi * 0.06 ** 2)
    assert share == pytest.approx(0.5 * 0.5516, rel=1e-3)
    assert model.shares(Motion(outputs(z=1.0))) == pytest.approx([share] * 4)
    centred = lost(model, [-5.0] * 4)
    assert centred[3] == pytest.approx(0.0, abs=1e-12) and centred[4] == pytest.approx(0.0, abs=1e-12)
    model.hold(Held(y=-0.05))
    port, starboard = model.shares(Motion(outputs(z=1.0)))[:2], model.shares(Motion(outputs(z=1.0)))[2:]
    assert min(port) > share > max(starboard)
    assert lost(model, [-5.0] * 4)[3] < -0.01                     # roll moment to port, N m


def test_a_swinging_object_is_where_its_rope_is():
    """With [pool.swing] the object's centre is the pivot plus the rope's direction, not its rigid place."""
    env = Environment(scenario("plant", pool={"swing": {}, "jets": {}}), PLANT, ESC)
    assert env.jets is not None and env.jets.swing is env.swing
    y = outputs(z=1.0, thrust1=-5.0, thrust2=-5.0, thrust3=-5.0, thrust4=-5.0)

    class Caught:
        offset_b = (0.0, -0.02, 0.45)
    env.hold(Caught(), y)
    assert env.jets.object_xy_b(Motion(y)) == pytest.approx((0.0, -0.02), abs=1e-12)
    env.swing.u = (math.sin(0.3), 0.0, math.cos(0.3))             # swung toward the bow
    x, _ = env.jets.object_xy_b(Motion(y))
    assert x == pytest.approx(env.swing.L * math.sin(0.3))
    shares = env.jets.shares(Motion(y))
    assert shares[1] > shares[0] and shares[2] > shares[3]          # the bow's thrusters (2, 3) more covered
    # on its rope about a free pivot the load reaches the robot at the pivot: the force, and the moment
    # of that force there only (none of the thrusters' own arms)
    acc = [0.0] * 6
    env.jets.add(0.0, H, Motion(y), acc)
    lift = sum(s * 5.0 * B[2, i] for i, s in enumerate(shares))
    assert acc[2] == pytest.approx(lift)
    np.testing.assert_allclose(acc[3:], np.cross(env.swing.pivot_b, acc[:3]), atol=1e-12)


def test_the_stem_passes_its_share_of_the_jets_moment_about_the_axes_it_is_clamped_on():
    """stem_moment_fraction beta, about the axes the hold clamps: a rope clamps none (force at the pivot
    only, whatever beta); a stem ({b} y and z) passes beta of the jets' moment about the pivot there,
    1 the rigid hold's load, and nothing more about {b} x, the axis it turns on."""
    y = outputs(z=1.0, thrust1=-5.0, thrust2=-4.0, thrust3=-6.0, thrust4=3.0)

    class Caught:
        offset_b = (0.0, -0.02, 0.45)

    def load_of(beta: float, hold: str | None) -> np.ndarray:
        pool = {"jets": {"stem_moment_fraction": beta}, **({"swing": {"hold": hold}} if hold else {})}
        env = Environment(scenario("plant", pool=pool), PLANT, ESC)
        env.hold(Caught(), y)
        acc = [0.0] * 6
        env.jets.add(0.0, H, Motion(y), acc)                    # hanging straight down, at the rigid place
        return np.array(acc)

    rope, rope_half = load_of(0.0, "rope"), load_of(0.5, "rope")
    half, clamped, rigid = load_of(0.5, "stem"), load_of(1.0, "stem"), load_of(0.0, None)
    assert np.abs(rigid[3:5]).max() > 0.05                                    # the jets' moment is there to pass
    np.testing.assert_allclose(rope_half, rope, atol=1e-12)                   # a rope passes none of it
    for acc in (half, clamped, rigid):
        np.testing.assert_allclose(acc[:3], rope[:3], atol=1e-12)             # the same force whatever the hold
    np.testing.assert_allclose(clamped[4:], rigid[4:], atol=1e-12)            # clamped in pitch and yaw: rigid
    np.testing.assert_allclose(half[4:], 0.5 * (rope[4:] + rigid[4:]), atol=1e-12)
    assert abs(rigid[3] - rope[3]) > 0.05
    assert half[3] == clamped[3] == pytest.approx(rope[3], abs=1e-12)         # free about {b} x: a rope's


def test_the_shipped_plant_declares_the_jets_and_the_ideal_profile_switches_them_off():
    shipped = load(resolve_scenario("plant"))
    assert shipped.object.width_m == 0.4 and shipped.pool.get("jets") is not None       # Table 1's 0.4 m
    assert Environment(shipped, PLANT, ESC).jets.acts
    ideal = Environment(load(resolve_scenario("plant"), overrides={"scenario.profile": "ideal"}), PLANT, ESC)
    assert ideal.jets is None
    narrow = Environment(scenario("ball", pool={"jets": {}}), PLANT, ESC)
    assert narrow.jets is not None and not narrow.jets.acts and not narrow.acting   # the ball: no width
