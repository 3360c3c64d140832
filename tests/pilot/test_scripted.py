"""The teleoperation pilot on synthetic views: step references, re-commanding during an overshoot,
the search with camera and sonar, the aim and its streams, the grasp tolerance."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from bench.pilot import View
from bench.pilot.scripted import Phase, ScriptedPilot
from bench.pilot.search import Eyes
from bench.pilot.stick import DepthStick
from bench.scenario import scenarios_dir
from bench.scenario.loader import load
from bench.scenario.pilot import Pilot

H = 0.01      # s, the bench's step


def scenario(name: str, seed: int | None = None, **pilot):
    s = load(scenarios_dir() / f"{name}.toml", overrides={f"pilot.{k}": v for k, v in pilot.items()})
    return s if seed is None else s.with_seed(seed)


def pilot(name: str, seed: int | None = None, **keys) -> ScriptedPilot:
    return ScriptedPilot(scenario(name, seed, **keys), 0.25, lambda holding: (1.0, -1.0), 1.0)


def view(t, x=0.0, y=0.0, depth=1.0, holding=False, gripper=None) -> View:
    gx, gy = gripper if gripper is not None else (x, y)
    return View(t, x, y, depth, 0.0, 0.0, 0.0, gx, gy, 0.0, holding)


# ------------------------------------------------------------------ step references
def test_a_depth_change_is_a_step_for_the_depth_loop():
    """The stick moves the reference at depth_rate_mps (1 m/s): 0.5 m in 0.5 s, well inside the depth
    loop's rise time, not the old 0.15 m/s ramp (3.3 s)."""
    stick = DepthStick(Pilot(), 1.0)
    stick.set_goal(1.5)
    sent = [stick.update(k * H, 1.0, H) for k in range(1, 101)]
    assert sent[49] == pytest.approx(1.5) and sent[48] < 1.5          # there after 0.5 s, not before
    assert all(b - a <= 1.0 * H + 1e-12 for a, b in zip(sent, sent[1:]))
    stick.set_goal(1.0, rate_mps=0.1)                                  # onto the object: slowly
    assert stick.update(1.01, 1.5, 1.0) == pytest.approx(1.4)


def test_the_pilot_steps_the_depth_reference_at_the_start():
    p = pilot("ball")
    start = p.s.start.depth_m
    refs = [p.update(view(k * H, 1.5, -0.6, start)).depth_m for k in range(200)]
    assert refs[0] == start
    reached = next(k for k, r in enumerate(refs) if r == p.p.approach_depth_m) * H
    assert reached == pytest.approx((p.p.approach_depth_m - start) / p.p.depth_rate_mps, abs=2 * H)


# ------------------------------------------------------------------ overshoot
def overshooting(stick: DepthStick, start: float, goal: float, peak_fraction: float, duration: float = 20.0):
    """Feed the stick a second-order response (zeta from the peak overshoot, omega_n 1.7 rad/s) to the
    reference it sends; returns times, depths and references."""
    zeta = -math.log(peak_fraction) / math.sqrt(math.pi**2 + math.log(peak_fraction) ** 2)
    wn, z, w = 1.7, start, 0.0
    stick.set_goal(goal)
    ts, zs, refs = [], [], []
    for k in range(int(duration / H)):
        t = k * H
        ref = stick.update(t, z, H)
        w += (wn**2 * (ref - z) - 2 * zeta * wn * w) * H
        z += w * H
        ts.append(t), zs.append(z), refs.append(ref)
    return np.array(ts), np.array(zs), np.array(refs)


def test_the_pilot_nudges_the_reference_back_during_an_overshoot():
    """Sec. 6.1.1: 20 % overshoot on a 0.5 m change, "the pilot changed the value": once he sees
    the robot 5 cm past the goal he moves the reference back past it (after his reaction time), then
    returns the stick to the goal when the robot turns back."""
    p = Pilot()
    stick = DepthStick(p, 1.0)
    t, z, ref = overshooting(stick, 1.0, 1.5, 0.2)
    (t_react, kind, nudged), = stick.recommands
    seen = t[np.argmax(z > 1.5 + p.overshoot_seen_m)]
    assert kind == "nudge" and t_react == pytest.approx(seen + p.reaction_time_s, abs=3 * H)
    assert nudged < 1.5                                       # back against the overshoot (shallower)
    assert ref[t >= t_react].min() == pytest.approx(nudged) and ref[-1] == 1.5     # and back to the goal
    free = overshooting(DepthStick(replace(p, overshoot_response="none"), 1.0), 1.0, 1.5, 0.2)[1]
    assert (free.max() - 1.5) / 0.5 == pytest.approx(0.2, abs=0.01)

    def back(depths):                                         # s until back within 2.5 cm after the peak
        peak = int(np.argmax(depths))
        return t[peak + int(np.argmax(depths[peak:] < 1.5 + p.overshoot_seen_m / 2))]
    assert back(z) < back(free)                               # the nudge brought the robot back sooner


def test_hold_keeps_the_depth_the_robot_reached():
    p = replace(Pilot(), overshoot_response="hold")
    stick = DepthStick(p, 1.0)
    t, z, ref = overshooting(stick, 1.0, 1.5, 0.2)
    (t_react, kind, held), = stick.recommands
    assert kind == "hold" and held > 1.5 + p.overshoot_seen_m and ref[-1] == pytest.approx(held)
    stick.set_goal(1.0)                                       # the next change: the goal again
    assert stick.wanted == 1.0


@pytest.mark.parametrize("peak, start, goal", [(0.05, 1.0, 1.5),     # 2.5 cm past: not noticed
                                               (0.4, 1.0, 1.2)])     # a small change: not watched
def test_no_recommand_without_a_seen_overshoot_of_a_large_change(peak, start, goal):
    stick = DepthStick(Pilot(), start)
    overshooting(stick, start, goal, peak)
    assert stick.recommands == []


def test_upward_changes_are_watched_too():
    stick = DepthStick(Pilot(), 1.5)
    _, z, ref = overshooting(stick, 1.5, 1.0, 0.2)
    (_, _, nudged), = stick.recommands
    assert nudged > 1.0 and ref[-1] == 1.0


# ------------------------------------------------------------------ search: camera and sonar
def test_the_camera_sees_what_lies_within_its_view():
    eyes = Eyes(Pilot(), (0.0, 0.0), 1.74, np.random.default_rng(0))
    radius = 0.74 * math.tan(0.5)                             # 1 m deep, the ball's top 1.74 m
    assert eyes.view_radius_m(1.0) == pytest.approx(radius)
    assert eyes.sees(0.99 * radius, 0.0, 1.0) and not eyes.sees(1.01 * radius, 0.0, 1.0)
    assert eyes.view_radius_m(1.8) == 0.0                     # below the object's top: nothing


def test_a_sonar_fix_misses_across_the_beam_by_range_times_the_bearing_error():
    p = replace(Pilot(), sonar_bearing_error_rad=0.05)
    eyes = Eyes(p, (1.0, 0.0), 1.74, np.random.default_rng(3))
    fixes = np.array([eyes.sonar_fix(-1.0, 0.0) for _ in range(4000)])
    ranges = np.hypot(fixes[:, 0] + 1.0, fixes[:, 1])
    assert np.allclose(ranges, 2.0)                            # the range is right
    assert np.std(fixes[:, 1]) == pytest.approx(2.0 * 0.05, rel=0.05)


def fly(p: ScriptedPilot, start_xy, depth, until: Phase, speed_mps=0.05, duration=300.0):
    """A synthetic robot at ``depth`` that moves at ``speed_mps`` toward where the pilot's tilt points
    (x from pitch, y from -roll with the test's effectiveness); returns the time ``until`` began."""
    x, y = start_xy
    for k in range(int(duration / H)):
        t = k * H
        sp = p.update(view(t, x, y, depth))
        if p.phase is until:
            return t
        vx, vy = sp.pitch_rad, -sp.roll_rad
        norm = math.hypot(vx, vy)
        if norm > 1e-9:
            x, y = x + speed_mps * H * vx / norm, y + speed_mps * H * vy / norm
    raise AssertionError(f"no {until} in {duration} s")


def test_in_view_from_the_start_there_is_no_sonar_scan():
    p = pilot("ball")
    obj = p.s.object
    t = fly(p, (obj.x_m, obj.y_m), p.p.approach_depth_m, Phase.APPROACH)
    dive = (p.p.approach_depth_m - p.s.start.depth_m) / p.p.depth_rate_mps
    assert p.search_s == pytest.approx(0.0, abs=2 * H) and p.eyes.fixes == 0 and t == pytest.approx(dive, abs=3 * H)


def test_out_of_view_the_pilot_scans_then_flies_to_the_fix_until_the_camera_sees_the_object():
    p = pilot("ball", sonar_sweep_s=6.0)
    obj, depth = p.s.object, p.p.approach_depth_m
    start = (obj.x_m + 1.0, obj.y_m)                          # 1 m away: outside the view (0.41 m)
    t = fly(p, start, depth, Phase.APPROACH, speed_mps=0.05)
    radius = p.eyes.view_radius_m(depth)
    flight = (1.0 - radius) / 0.05                            # s, straight to the fix at 5 cm/s
    assert p.eyes.fixes == 1
    dive = (depth - p.s.start.depth_m) / p.p.depth_rate_mps
    assert p.search_s == pytest.approx(6.0 + flight, rel=0.05) and t == pytest.approx(dive + p.search_s, abs=0.05)


# ------------------------------------------------------------------ the aim
@pytest.mark.parametrize("name, tolerance_m", [("ball", 0.025), ("bottle", 0.02), ("plant", 0.015)])
def test_the_pilot_closes_only_with_the_gripper_well_within_what_it_can_catch(name, tolerance_m):
    p = pilot(name)
    assert p.grasp_tol_m == pytest.approx(tolerance_m)
    assert p.grasp_tol_m <= p.s.object.capture_radius_m / 2


def _spread(p: ScriptedPilot, try_number: int, n: int = 4000) -> float:
    p.try_number = try_number
    misses = [math.hypot(ax - p.object_xy[0], ay - p.object_xy[1]) for ax, ay in (p._new_aim() for _ in range(n))]
    return math.sqrt(sum(m * m for m in misses) / (2 * n))         # 1 sigma per axis


def test_each_miss_shrinks_the_aim_error_by_the_retry_factor():
    p = pilot("bottle")
    sigma, factor = p.p.aim_error_m, p.p.retry_aim_factor
    for try_number in (1, 2, 3, 5):
        assert _spread(p, try_number) == pytest.approx(sigma * factor ** (try_number - 1), rel=0.05)


def test_the_aims_come_from_the_seed_and_not_from_the_sonar():
    """The pilot's aim and sonar draw from streams of their own: the same seed gives the same aims
    whatever the sonar drew before (a model's draws never shift another's)."""
    a, b = pilot("bottle", seed=7), pilot("bottle", seed=7, sonar_bearing_error_rad=0.3)
    for _ in range(5):
        b.eyes.sonar_fix(0.0, 0.0)
    assert [a._new_aim() for _ in range(4)] == [b._new_aim() for _ in range(4)]
    assert pilot("bottle", seed=8)._new_aim() != pilot("bottle", seed=7)._new_aim()


def test_in_a_current_that_never_lets_the_robot_settle_the_pilot_goes_down_after_the_approach_timeout():
    """The robot wanders 6 cm around the aim (more than position_tol_m, 4 cm): never steady, the pilot
    still lowers the gripper after approach_timeout_s instead of lining up forever."""
    p = pilot("ball", approach_timeout_s=30.0)
    obj, depth = p.s.object, p.p.approach_depth_m
    fly(p, (obj.x_m, obj.y_m), depth, Phase.APPROACH)
    t0 = p.phase_start
    k = 0
    while p.phase is Phase.APPROACH:
        k += 1
        t = t0 + k * H
        assert t - t0 < 31.0, "still lining up after the timeout"
        off = 0.06 * np.array([math.cos(0.3 * t), math.sin(0.3 * t)])
        p.update(view(t, p.aim[0] + off[0], p.aim[1] + off[1], p.stick.wanted))
    assert p.phase is Phase.DESCEND and t - t0 == pytest.approx(30.0, abs=2 * H)


def test_the_pilot_holds_the_stick_past_the_goal_against_a_steady_offset():
    """Sec. 6.2.1, "constant error between the signals ... the response follows the reference": a robot that
    settles 7 cm above whatever reference it gets (an uncompensated buoyancy, no integral action).  The pilot
    moves the reference deeper until the robot sits within depth_trim_seen_m of his goal; the error between
    the reference and the depth stays 7 cm, and the trim stays for the next goal."""
    p = replace(Pilot(), depth_trim_s=20.0, depth_trim_seen_m=0.01)
    stick, z = DepthStick(p, 1.0), 1.0 - 0.07
    stick.set_goal(1.2)
    for k in range(int(300.0 / H)):
        ref = stick.update(k * H, z, H)
        z += (ref - 0.07 - z) * H / 1.0                        # first order, 1 s, 7 cm high
    assert abs(z - 1.2) == pytest.approx(p.depth_trim_seen_m, abs=2e-3)   # where the pilot stops correcting
    assert ref - z == pytest.approx(0.07, abs=1e-3) and stick.target == 1.2
    stick.set_goal(0.8)
    assert stick.wanted == pytest.approx(0.8 + stick.trim) and stick.trim == pytest.approx(0.07 - 0.01, abs=2e-3)


def test_without_a_trim_the_pilot_leaves_the_offset_alone():
    p = replace(Pilot(), depth_trim_s=0.0)
    stick, z = DepthStick(p, 1.0), 0.93
    for k in range(int(100.0 / H)):
        ref = stick.update(k * H, z, H)
        z += (ref - 0.07 - z) * H
    assert ref == 1.0 and stick.trim == 0.0


def _held_position_error(tilt_trim_s: float, roll_offset_rad: float = 0.065, duration: float = 600.0) -> float:
    """A robot that rolls roll_offset_rad more than it is told (its own centre of mass off centre) and moves
    sideways at 1 m/s per N of what its roll buys (the test pilot's effectiveness: -1 N/rad); the pilot holds
    the start position (diving to a depth it never reaches).  Returns how far off it the robot ends (m)."""
    p = pilot("ball", tilt_trim_s=tilt_trim_s)
    y0 = p.s.start.y_m
    x, y = p.s.start.x_m, y0
    for k in range(int(duration / H)):
        sp = p.update(view(k * H, x, y, p.s.start.depth_m))
        y += -(sp.roll_rad + roll_offset_rad) * H               # force_y = -roll (N), 1 m/s per N
    assert p.phase is Phase.DIVE
    return abs(y - y0)


def test_the_pilot_holds_the_stick_over_when_the_robot_does_not_get_there():
    """Without the trim the pilot's PD leaves the robot where a tilt of its error's worth balances the roll
    offset (0.065 / 0.8 = 8 cm off); with it he holds the stick over until the robot is there."""
    assert _held_position_error(0.0) == pytest.approx(0.065 / ScriptedPilot.KP, rel=0.02)
    assert _held_position_error(30.0) < 0.005
