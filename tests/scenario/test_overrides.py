"""--set / load(path, overrides): dotted keys, TOML values, validated like the file; expect; --keys."""
from __future__ import annotations

import dataclasses

import pytest

from bench import api
from bench.cli import main
from bench.cosim.verdict import expected_status
from bench.scenario.loader import Pilot, key_reference
from bench.scenario.overrides import parse_assignment
from bench.scenario.schema import ScenarioError


def test_overrides_set_numbers_lists_and_array_items():
    s = api.load("faults/esc_dead", {"scenario.duration_s": 12, "pilot.carry_depths_m": [1.2, 1.4],
                                     "faults.0.start_s": 5.0})
    assert s.info.duration_s == 12.0
    assert s.pilot.carry_depths_m == (1.2, 1.4)
    assert s.faults[0].start_s == 5.0
    assert api.load("faults/esc_dead").info.duration_s == 16.0          # the file is unchanged


def test_an_overridden_value_is_validated_like_the_file():
    with pytest.raises(ScenarioError, match=r"\[scenario\]\.duration_s: expected a number >= 1"):
        api.load("ball", [("scenario.duration_s", 0.1)])
    with pytest.raises(ScenarioError, match=r"\[pilot\]\.no_such_key"):
        api.load("ball", {"pilot.no_such_key": 1})
    with pytest.raises(ScenarioError, match=r"--set faults\.7"):
        api.load("faults/esc_dead", {"faults.7.start_s": 1.0})


def test_assignments_are_toml_or_a_bare_string():
    assert parse_assignment("scenario.duration_s=30") == ("scenario.duration_s", 30)
    assert parse_assignment("pilot.carry_yaws_rad=[0.0, 0.5]") == ("pilot.carry_yaws_rad", [0.0, 0.5])
    assert parse_assignment("run.controller=none") == ("run.controller", "none")
    assert parse_assignment('run.controller="udrobot-controller --x"') == ("run.controller", "udrobot-controller --x")
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_assignment("duration_s")


def test_expect_defaults_to_pass_and_the_fault_scenarios_declare_theirs():
    assert api.load("ball").info.expect == "pass"
    assert api.load("faults/esc_dead").info.expect == "fail"
    assert api.load("faults/controller_kill").info.expect == "error"
    with pytest.raises(ScenarioError, match=r"\[scenario\]\.expect: expected a string one of 'pass', 'fail', 'error'"):
        api.load("ball", {"scenario.expect": "maybe"})


@pytest.mark.parametrize("verdict, expect, status", [
    ("pass", "pass", 0), ("fail", "pass", 1), ("error", "pass", 3),
    ("fail", "fail", 0), ("pass", "fail", 1), ("error", "fail", 3), ("error", "error", 0), ("pass", "error", 1)])
def test_the_exit_status_of_bench_run_honours_expect(verdict, expect, status):
    assert expected_status(verdict, expect) == status


def test_list_keys_prints_every_key_with_its_default():
    text = "\n".join(key_reference())
    for f in dataclasses.fields(Pilot):
        assert f"  {f.name} = " in text or f"  {f.name} (unset)" in text
    assert "depth_rate_mps = 1   " in text and "carry_yaws_rad = [0, 0.8, -0.6]" in text
    assert "  name (required)" in text


def test_bench_list_shows_the_fault_scenarios(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "faults/esc_dead" in out and "(expect fail)" in out and out.splitlines()[0].startswith("ball")


def test_a_bad_set_is_bad_input(capsys):
    assert main(["run", "ball", "--set", "scenario.duration_s=-1", "-q"]) == 2
    assert "[scenario].duration_s" in capsys.readouterr().err
    assert main(["run", "ball", "--set", "duration_s", "-q"]) == 2
