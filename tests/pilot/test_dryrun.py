"""The pilot alone against a stand-in closed loop (bench.pilot.dryrun): how many tries the seeds
take and why, and the shipped procedures' timelines (Section 6) at their own seeds.  No FMU, no bus:
a run takes a fraction of a second."""
from __future__ import annotations

import collections
import functools

import pytest

from bench.controller.config import default_config
from bench.pilot.dryrun import rehearse
from bench.scenario import scenarios_dir
from bench.scenario.loader import load

DEPTH = default_config().gains()["depth"]          # the shipped controller's depth design
#: Tries do not depend on the pilot's tempo: a quick pilot, long enough to grasp at the last try.
QUICK = {"pilot.retry_pause_s": 2.0, "pilot.inspect_s": 1.0, "scenario.duration_s": 250.0}
SEEDS = range(30)


def dry(name: str, seed: int | None = None, overrides=None, h: float = 0.05, **kw):
    s = load(scenarios_dir() / f"{name}.toml", overrides=overrides or {})
    return rehearse(s if seed is None else s.with_seed(seed), DEPTH.omega_n, DEPTH.zeta, h=h, **kw)


def tries(name: str, **overrides) -> collections.Counter:
    return _tries(name, tuple(sorted(overrides.items())))


@functools.lru_cache(maxsize=None)
def _tries(name: str, overrides: tuple) -> collections.Counter:
    return collections.Counter(dry(name, seed, {**QUICK, **dict(overrides)}, h=0.1).tries for seed in SEEDS)


@pytest.mark.parametrize("name", ["bottle", "plant"])
def test_the_bottle_and_the_plant_take_several_tries_from_the_aim_alone(name):
    """Sec. 6.2, 6.3: "Four tries were necessary".  In the dry run the robot holds its place perfectly,
    so the tries come from the aim error against what the fingers can catch (the rope, the stem under
    the leaves) alone: 3 or 4 the commonest, never more than allowed.  In the pool the robot's station
    keeping over the floor adds misses; ``bench calibrate`` judges the tries there (docs/calibration.md)."""
    count = tries(name)
    mean = sum(k * n for k, n in count.items()) / len(SEEDS)
    assert 0 not in count                                          # every seed grasps
    assert max(count) <= load(scenarios_dir() / f"{name}.toml").pilot.max_tries
    assert count.most_common(1)[0][0] in (3, 4) and 2.5 <= mean <= 4.5, count


def test_the_ball_is_mostly_grasped_at_the_first_try():
    count = tries("ball")
    assert count[1] >= 0.85 * len(SEEDS) and max(count) <= 2, count


def test_the_tries_come_from_the_aim_error_against_the_capture_radius():
    """The physical cause, not a counter: a wider catch or a better aim takes fewer tries."""
    def mean(count):
        return sum(k * n for k, n in count.items()) / sum(count.values())
    rope = mean(tries("bottle"))
    assert mean(tries("bottle", **{"object.capture_radius_m": 0.08})) < rope - 0.5
    assert mean(tries("bottle", **{"object.capture_radius_m": 0.02})) > rope + 0.5
    assert mean(tries("bottle", **{"pilot.aim_error_m": 0.03})) < rope - 1.0
    assert tries("bottle", **{"pilot.aim_error_m": 0.0}) == {1: len(SEEDS)}


def test_the_same_seed_flies_the_same_procedure():
    a, b = dry("bottle", 4, QUICK, h=0.1), dry("bottle", 4, QUICK, h=0.1)
    assert a.phases == b.phases and a.tries == b.tries and a.grasp_s == b.grasp_s


@pytest.mark.parametrize("name, release_s", [
    ("ball", 460.0),         # "Around 460 s, the ball was released" (6.1.1)
    ("bottle", 900.0),
    ("plant", 940.0),        # "over 900 s" (6.3.2)
])
def test_the_shipped_procedures_follow_their_script(name, release_s):
    """The script's order and its fixed times at the scenario's own seed.  When the grasp comes against
    the paper's (ball ~120 s, bottle ~700 s, plant ~630 s) is a question for the pool, where the
    robot's station keeping sets the tries and the lining up takes longer: ``bench calibrate`` judges it.
    The pilot's tempo (``retry_pause_s``) was fitted there; the dry run, in still water, grasps earlier."""
    scenario = load(scenarios_dir() / f"{name}.toml")
    r = dry(name)
    assert 1 <= r.tries <= scenario.pilot.max_tries
    assert r.grasp_s < r.release_s
    assert r.release_s == pytest.approx(release_s, abs=1.0)
    done, = r.phase_times("DONE")
    # the test ends end_when_done_s after the procedure, well inside the limit of 1.3 x the paper's time
    assert scenario.info.end_when_done_s == 10.0
    assert done + scenario.info.end_when_done_s < scenario.info.duration_s / 1.2
    search_end, = r.phase_times("APPROACH")[:1]
    assert r.search_s > scenario.pilot.sonar_sweep_s and r.sonar_fixes >= 1   # searched before going down
    assert search_end < r.phase_times("DESCEND")[0]


def test_the_carry_holds_share_the_time_left_before_the_planned_release():
    """Stage 3: a late grasp shortens the holds (down to carry_hold_min_s), an early one lengthens them."""
    s = load(scenarios_dir() / "bottle.toml")
    p = s.pilot
    for seed in (2, 3):                                        # two seeds, two grasp times
        r = dry("bottle", seed)
        take_off, = r.phase_times("TAKE_OFF")
        carry, = r.phase_times("CARRY")
        hold = max(p.carry_hold_min_s, (p.release_at_s - p.carry_allow_s - take_off) / len(p.carry_depths_m))
        assert carry - take_off == pytest.approx(len(p.carry_depths_m) * hold, abs=0.2)
