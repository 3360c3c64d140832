"""The reference-profile pilot: the [profile] section, steps and ramps, the last stage, a short run."""
from __future__ import annotations

import numpy as np
import pytest

from bench import api
from bench.pilot import View
from bench.pilot.profile import ProfilePilot
from bench.telemetry.table import Telemetry
from bench.scenario.loader import LAST_STAGE_BOUND, from_document
from bench.scenario.schema import ScenarioError


def doc(points, interpolation="step", **scenario):
    return {"scenario": {"name": "p", "duration_s": 10.0, **scenario}, "start": {"depth_m": 0.5, "yaw_rad": 0.1},
            "pilot": {"kind": "profile"}, "profile": {"interpolation": interpolation, "points": points}}


def view(t):
    return View(t, 0, 0, 0, 0, 0, 0, 0, 0, 0, False)


def test_steps_hold_and_carry_missing_references_over(tmp_path):
    pilot = ProfilePilot(from_document(doc([{"time_s": 1.0, "depth_m": 1.0},
                                            {"time_s": 3.0, "yaw_rad": 0.5, "gripper_close": True}]),
                                       tmp_path / "p.toml"))
    before = pilot.update(view(0.5))
    assert (before.depth_m, before.yaw_rad, before.gripper_close) == (0.5, 0.1, False)      # the start
    first = pilot.update(view(2.9))
    assert (first.depth_m, first.yaw_rad) == (1.0, 0.1) and pilot.stage == 1
    second = pilot.update(view(3.0))
    assert (second.depth_m, second.yaw_rad, second.gripper_close) == (1.0, 0.5, True) and pilot.stage == 2


def test_linear_interpolation_ramps_between_points(tmp_path):
    pilot = ProfilePilot(from_document(doc([{"time_s": 0.0, "depth_m": 1.0}, {"time_s": 4.0, "depth_m": 1.4}],
                                           "linear"), tmp_path / "p.toml"))
    assert pilot.update(view(1.0)).depth_m == pytest.approx(1.1)
    assert pilot.update(view(5.0)).depth_m == pytest.approx(1.4)


def test_a_profile_needs_no_object_and_gets_the_last_stage_bound(tmp_path):
    s = from_document(doc([{"time_s": 0.0, "depth_m": 1.0}]), tmp_path / "p.toml")
    assert s.object.name == "none"
    bound = s.bounds[-1]
    assert (bound.name, bound.metric, bound.min) == (LAST_STAGE_BOUND, "stages_reached", 2)
    off = from_document(doc([{"time_s": 0.0}], require_last_stage=False), tmp_path / "p.toml")
    assert off.bounds == ()
    assert api.load("faults/esc_dead").bounds[-1].name != LAST_STAGE_BOUND          # opt-in for the grasp
    assert api.load("faults/esc_dead", {"scenario.require_last_stage": True}).bounds[-1].min == 4
    assert api.load("ball").bounds[-1].name == LAST_STAGE_BOUND          # the shipped procedures opt in


@pytest.mark.parametrize("points, key", [
    ([], "[profile].points"),
    ([{"time_s": 2.0}, {"time_s": 1.0}], "[profile].points[1].time_s"),
    ([{"time_s": 0.0, "depth_m": 2.5}], "[profile].points[0].depth_m"),
    ([{"time_s": 0.0, "speed": 1}], "[profile].points[0].speed"),
])
def test_bad_profiles_name_the_key(tmp_path, points, key):
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        from_document(doc(points), tmp_path / "p.toml")


def test_a_profile_section_needs_the_profile_pilot(tmp_path):
    d = doc([{"time_s": 0.0}])
    d["pilot"] = {}
    with pytest.raises(ScenarioError, match=r"\[pilot\]\.kind"):
        from_document(d, tmp_path / "p.toml")


def test_points_from_a_csv_next_to_the_scenario(tmp_path):
    (tmp_path / "steps.csv").write_text("time_s,depth_m,yaw_rad,gripper_close\n0,1.0,,0\n5,1.5,0.3,1\n")
    d = doc([])
    d["profile"] = {"csv": "steps.csv"}
    s = from_document(d, tmp_path / "p.toml")
    assert [(p.time_s, p.depth_m, p.yaw_rad, p.gripper_close) for p in s.profile.points] == [
        (0.0, 1.0, None, False), (5.0, 1.5, 0.3, True)]
    (tmp_path / "steps.csv").write_text("time_s,depth\n0,1\n")
    with pytest.raises(ScenarioError, match="column 'depth'"):
        from_document(d, tmp_path / "p.toml")


def test_a_short_profile_run_steps_the_reference_and_reaches_its_last_stage(tmp_path, fmu_path):
    scenario = api.load("profiles/depth_steps", {
        "scenario.duration_s": 8.0,
        "profile.points": [{"time_s": 0.0, "depth_m": 1.0}, {"time_s": 4.0, "depth_m": 1.3}],
        "bounds": []})
    result = api.run(scenario, out=tmp_path, report=False, fmu=fmu_path)
    assert result.verdict == "pass" and result.bound(LAST_STAGE_BOUND)["value"] == 2
    tel = Telemetry.load(tmp_path / "telemetry.csv")
    t, ref = tel.time_s, tel["ref_depth_m"]
    assert np.all(ref[(t > 0.5) & (t < 3.9)] == pytest.approx(1.0))
    assert np.all(ref[t > 4.1] == pytest.approx(1.3))              # a step, not a ramp
    assert tel["depth_m"][-1] > 1.1                                  # and the robot follows it
