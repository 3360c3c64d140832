"""[pool.swing]: the object on its rope is a submerged spherical pendulum about the grasp point; clamped at
its stem by fingers that close along {b} x, a planar one across the robot."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from bench.errors import BenchError
from bench.pool import HOLDS, Environment
from bench.pool.frames import Motion
from bench.pool.swing import StemModel, SwingModel, period_s
from bench.scenario.loader import Object
from bench.scenario.pool import water
from bench.scenario.pool.water import Swing
from support.pool import ESC, PLANT, outputs, scenario

H = 0.01
RHO, G = PLANT["rho"], PLANT["g"]
#: the bottle of Table 1 on its rope (bottle.toml), and the plant hanging at its stem (plant.toml)
BOTTLE = Object(name="bottle", mass_kg=0.770, volume_m3=0.000750, x_m=0.0, y_m=0.0, added_mass_kg=0.375,
                drag_Kq=3.0, hang_m=0.05)
PLANT_OBJECT = Object(name="plant", mass_kg=0.31, volume_m3=0.000221, x_m=0.0, y_m=0.0, added_mass_kg=2.0,
                      drag_Kq=50.0, hang_m=0.2)


class Held:
    """What the master hands the model at capture: the object's rigid position in {b}."""

    def __init__(self, hang_m: float):
        self.offset_b = (0.01, -0.02, 0.25 + hang_m)


def released(obj: Object, angle: float, damping: float = 0.0, steps: int = 6000, axis: str = "theta",
             model: type[SwingModel] = SwingModel):
    """Caught while the robot was tilted by ``angle``, then the robot is level and still: the
    object swings freely.  Returns the angle series a (about y) and b (about x), rad."""
    swing = model(Swing(source="assumed", damping_ratio=damping), obj, PLANT, H)
    swing.hold(Held(obj.hang_m), Motion(outputs(z=1.0, **{axis: angle})))
    level = Motion(outputs(z=1.0))
    series = []
    for k in range(steps):
        swing.add(k * H, H, level, [0.0] * 6)
        series.append(swing.angles())
    return np.array(series)


def measured_period(x: np.ndarray) -> float:
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    frac = -x[up] / (x[up + 1] - x[up])                     # interpolated crossing
    return float(np.diff(up + frac).mean() * H)


@pytest.mark.parametrize("obj", [BOTTLE, PLANT_OBJECT], ids=["bottle", "plant"])
def test_the_small_angle_period_is_the_submerged_pendulum_s(obj):
    """T = 2 pi sqrt(L (m + m_a) / ((m - rho V) g)): 3.27 s for the bottle, 4.56 s for the plant."""
    T = period_s(obj, RHO, G)
    no_drag = replace(obj, drag_Kq=0.0)
    a = released(no_drag, 0.03)[:, 0]
    assert measured_period(a) == pytest.approx(T, rel=0.01)
    assert np.abs(a).max() == pytest.approx(0.03, rel=0.01)            # undamped: it keeps its amplitude
    assert T == pytest.approx({"bottle": 3.27, "plant": 4.56}[obj.name], abs=0.01)


def test_a_released_swing_about_the_other_axis_has_the_same_period_and_damping_slows_it_down():
    T = period_s(BOTTLE, RHO, G)
    b = released(replace(BOTTLE, drag_Kq=0.0), 0.03, axis="phi")[:, 1]
    assert measured_period(-b) == pytest.approx(T, rel=0.01)

    def decay_rate(a):                              # from the peaks: |a| ~ exp(-rate t)
        peaks = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
        return -np.polyfit(peaks * H, np.log(a[peaks]), 1)[0]

    omega0 = 2 * math.pi / T
    linear = released(replace(BOTTLE, drag_Kq=0.0), 0.05, damping=0.05)[:, 0]
    assert decay_rate(linear) == pytest.approx(0.05 * omega0, rel=0.02)         # exp(-zeta omega_0 t)
    # the object's own drag (the plant's leaves: K_q = 50 N s2/m2) damps it further
    leaves = np.abs(released(PLANT_OBJECT, 0.1, damping=0.05)[-500:, 0]).max()
    no_leaves = np.abs(released(replace(PLANT_OBJECT, drag_Kq=0.0), 0.1, damping=0.05)[-500:, 0]).max()
    assert leaves < 0.5 * no_leaves


def test_hanging_still_below_a_tilted_robot_it_gives_the_moment_of_its_weight_moved():
    """The robot pitched by theta and still: the object settles under the pivot, not along {b} z.  The
    extra moment is (r_swung - r_rigid) x W e_b = (0, L W sin(theta), 0), and no extra force."""
    theta = 0.2
    swing = SwingModel(Swing(source="assumed", damping_ratio=0.5), BOTTLE, PLANT, H)
    tilted = Motion(outputs(z=1.0, theta=theta))
    swing.hold(Held(BOTTLE.hang_m), Motion(outputs(z=1.0)))
    for k in range(6000):
        acc = [0.0] * 6
        swing.add(k * H, H, tilted, acc)
    W = (BOTTLE.mass_kg - RHO * BOTTLE.volume_m3) * G
    np.testing.assert_allclose(acc[:3], 0.0, atol=1e-9)
    np.testing.assert_allclose(acc[3:], [0.0, BOTTLE.hang_m * W * math.sin(theta), 0.0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(swing.direction_n(), [0.0, 0.0, 1.0], atol=1e-6)   # plumb


def test_level_and_still_it_adds_nothing_and_a_pivot_that_accelerates_drives_it():
    swing = SwingModel(Swing(source="assumed"), BOTTLE, PLANT, H)
    swing.hold(Held(BOTTLE.hang_m), Motion(outputs(z=1.0)))
    acc = [0.0] * 6
    swing.add(0.0, H, Motion(outputs(z=1.0)), acc)
    assert acc == [0.0] * 6
    pushed = Motion(outputs(z=1.0, du=0.5))                          # the robot accelerates forward
    for k in range(20):
        acc = [0.0] * 6
        swing.add(k * H, H, pushed, acc)
    assert swing.angles()[0] < -1e-3                                    # the object lags behind (toward -x)
    assert acc[0] > 0.0          # so the robot pushes less of its inertia than the rigid payload made it push
    released_swing = swing.held
    swing.release()
    assert released_swing and not swing.held


def test_a_floating_object_or_one_held_at_the_fingers_does_not_swing():
    floats = replace(BOTTLE, mass_kg=0.5)                            # lighter than the water it displaces
    at_fingers = replace(BOTTLE, hang_m=0.0)
    for obj in (floats, at_fingers):
        swing = SwingModel(Swing(source="assumed"), obj, PLANT, H)
        swing.hold(Held(obj.hang_m), Motion(outputs(z=1.0, theta=0.2)))
        acc = [0.0] * 6
        swing.add(0.0, H, Motion(outputs(z=1.0)), acc)
        assert not swing.swings and not swing.held and acc == [0.0] * 6
    assert period_s(floats, RHO, G) == math.inf


def test_a_rope_thrown_out_horizontal_stays_on_its_sphere_and_falls_back():
    """A near-neutral bottle (gamma g = 0.17 m/s^2) is thrown far out by the robot's own accelerations;
    with the rope horizontal (the singular direction of a spherical parametrisation, where a bottle run
    once blew up) the swing stays finite, on the sphere, and falls back under the pivot."""
    swing = SwingModel(Swing(source="assumed", damping_ratio=0.5), BOTTLE, PLANT, H)
    level = Motion(outputs(z=1.0))
    swing.hold(Held(BOTTLE.hang_m), level)
    swing.u, swing.du = (0.0, 1.0, 0.0), (0.0, 0.0, 3.0)          # horizontal, moving fast
    for k in range(6000):
        acc = [0.0] * 6
        swing.add(k * H, H, level, acc)
        assert all(math.isfinite(x) and (k == 0 or abs(x) < 5.0) for x in acc)   # (step 0: the jump set above)
        assert math.fsum(c * c for c in swing.u) == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(swing.direction_n(), [0.0, 0.0, 1.0], atol=1e-3)


def test_a_stem_swings_across_the_robot_with_the_pendulums_period_and_not_along_it():
    """Clamped at its stem (hold = "stem"), the plant swings about {b} x with the submerged pendulum's
    period, as on a rope; caught under a pitched robot it does not swing about y at all."""
    T = period_s(PLANT_OBJECT, RHO, G)
    stem = StemModel(Swing(source="assumed", damping_ratio=0.0), replace(PLANT_OBJECT, drag_Kq=0.0), PLANT, H)
    level = Motion(outputs(z=1.0))
    stem.hold(Held(PLANT_OBJECT.hang_m), level)
    stem.phi = 0.03                                             # swung toward starboard, let go
    across = []
    for k in range(6000):
        stem.add(k * H, H, level, [0.0] * 6)
        across.append(stem.angles())
    across = np.array(across)
    assert measured_period(across[:, 1]) == pytest.approx(T, rel=0.01)
    assert np.abs(across[:, 1]).max() == pytest.approx(0.03, rel=0.01)
    np.testing.assert_allclose(across[:, 0], 0.0, atol=1e-12)
    along = released(PLANT_OBJECT, 0.03, model=StemModel)
    np.testing.assert_allclose(along, 0.0, atol=1e-12)          # caught pitched, it levelled with the robot


def test_a_stem_moves_with_the_robot_in_pitch_and_hangs_plumb_in_roll():
    """Under a robot pitched by theta the clamped stem stays along {b} z: the FMU's rigid payload is all
    there is, nothing added (the rope adds (0, L W sin theta, 0)).  Under a rolled robot it settles plumb,
    as the rope does: (L W sin phi, 0, 0)."""
    W = (PLANT_OBJECT.mass_kg - RHO * PLANT_OBJECT.volume_m3) * G
    L = PLANT_OBJECT.hang_m

    def settled(model, **tilt):
        swing = model(Swing(source="assumed", damping_ratio=0.5), PLANT_OBJECT, PLANT, H)
        swing.hold(Held(L), Motion(outputs(z=1.0)))
        tilted = Motion(outputs(z=1.0, **tilt))
        for k in range(6000):
            acc = [0.0] * 6
            swing.add(k * H, H, tilted, acc)
        return swing, np.array(acc)

    stem, acc = settled(StemModel, theta=0.2)
    np.testing.assert_allclose(acc, 0.0, atol=1e-9)
    np.testing.assert_allclose(stem.direction_n(), Motion(outputs(z=1.0, theta=0.2)).to_n((0, 0, 1)), atol=1e-9)
    _, rope = settled(SwingModel, theta=0.2)
    assert rope[4] == pytest.approx(L * W * math.sin(0.2), rel=1e-6)
    stem, acc = settled(StemModel, phi=0.2)
    np.testing.assert_allclose(acc, [0.0, 0.0, 0.0, L * W * math.sin(0.2), 0.0, 0.0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(stem.direction_n(), [0.0, 0.0, 1.0], atol=1e-6)         # plumb


def test_a_stem_lags_a_robot_that_rolls_or_moves_sideways_but_not_one_that_moves_forward():
    forward, sideways, rolling = (Motion(outputs(z=1.0, **a)) for a in ({"du": 0.5}, {"dv": 0.5}, {"dp": 1.0}))
    for motion, lags in ((forward, False), (sideways, True), (rolling, True)):
        stem = StemModel(Swing(source="assumed"), PLANT_OBJECT, PLANT, H)
        stem.hold(Held(PLANT_OBJECT.hang_m), Motion(outputs(z=1.0)))
        for k in range(20):
            acc = [0.0] * 6
            stem.add(k * H, H, motion, acc)
        assert (abs(stem.phi) > 1e-3) is lags
        assert (abs(acc[1]) > 1e-6) is lags and abs(acc[0]) < 1e-12       # the reaction: across only
    assert stem.phi > 0.0                     # rolling starboard down, the free bob is left behind toward +y


def test_the_hold_picks_the_model_and_an_unknown_hold_names_the_key():
    assert set(HOLDS) == set(water.HOLDS) == {"rope", "stem"}        # a model for every hold the schema allows
    for hold, cls in HOLDS.items():
        env = Environment(scenario("plant", pool={"swing": {"hold": hold}}), PLANT, ESC)
        assert type(env.swing) is cls
    with pytest.raises(BenchError, match="hold"):
        scenario("plant", pool={"swing": {"hold": "chain"}})
