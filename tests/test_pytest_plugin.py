"""The pytest plugin: scenario files as tests, expect, seeds, JUnit properties, the ini option."""
from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from bench.scenario.resolve import resolve_scenario

pytest_plugins = ["pytester"]


@pytest.fixture
def scenarios(pytester):
    folder = pytester.path / "scn"
    folder.mkdir()
    shutil.copy(resolve_scenario("faults/esc_dead"), folder / "esc_dead.toml")
    (folder / "not_a_scenario.toml").write_text("[tool.x]\na = 1\n")
    return folder


def test_collects_one_item_per_scenario_and_per_seed(pytester, scenarios):
    result = pytester.runpytest("--collect-only", "-q", str(scenarios), "--bench-seeds", "1,2")
    result.stdout.fnmatch_lines(["*esc_dead.toml::esc_dead[[]seed=1[]]", "*esc_dead.toml::esc_dead[[]seed=2[]]"])
    assert "not_a_scenario" not in result.stdout.str()


def test_the_ini_option_adds_scenarios_to_a_bare_pytest(pytester, scenarios):
    pytester.makeini("[pytest]\nbench_scenarios = scn\n")
    result = pytester.runpytest("--collect-only", "-q")
    result.stdout.fnmatch_lines(["*esc_dead.toml::esc_dead"])


def test_a_bad_scenario_is_a_collection_error_naming_the_key(pytester, scenarios):
    result = pytester.runpytest("--collect-only", "-q", str(scenarios), "--bench-set", "scenario.duration_s=-1")
    result.stdout.fnmatch_lines(["*[[]scenario[]].duration_s: expected a number >= 1*"])
    assert result.ret != 0


def test_a_run_passes_when_its_verdict_is_expected_and_reports_bounds(pytester, scenarios, fmu_path):
    junit = pytester.path / "junit.xml"
    result = pytester.runpytest(str(scenarios), "--bench-set", "scenario.duration_s=12",
                                "--bench-out", str(pytester.path / "runs"), f"--junitxml={junit}")
    result.assert_outcomes(passed=1)
    case = ET.parse(junit).find(".//testcase")
    props = {p.get("name"): p.get("value") for p in case.iter("property")}
    assert props["verdict"] == "fail" and props["roll RMS error.passed"] == "False"
    assert float(props["roll RMS error.value"]) > float(props["roll RMS error.limit"]) == 0.005
    assert props["roll RMS error.unit"] == "rad"
    assert (pytester.path / "runs" / "esc_dead-esc_dead" / "summary.json").is_file()
    assert props["run_dir"].endswith("esc_dead-esc_dead")


def test_a_run_fails_when_its_verdict_is_not_expected(pytester, scenarios, fmu_path):
    result = pytester.runpytest(str(scenarios), "--bench-set", "scenario.duration_s=12",
                                "--bench-set", 'scenario.expect="pass"')
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*verdict fail, expected pass*", "*run folder: *"])
