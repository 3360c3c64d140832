"""The plugin under pytest-xdist: two scenario runs on two workers, each on its own bus."""
from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET

import pytest

from bench.scenario.resolve import resolve_scenario

pytest_plugins = ["pytester"]
pytest.importorskip("xdist")


def test_scenarios_run_in_parallel_workers(pytester, fmu_path):
    folder = pytester.path / "scn"
    folder.mkdir()
    for name in ("esc_dead", "gripper_fail_close"):
        shutil.copy(resolve_scenario(f"faults/{name}"), folder / f"{name}.toml")
    junit = pytester.path / "junit.xml"
    result = pytester.runpytest_subprocess(str(folder), "-n", "2", "-p", "no:cacheprovider",
                                           "--bench-set", "scenario.duration_s=12", f"--junitxml={junit}")
    result.assert_outcomes(passed=2)
    cases = ET.parse(junit).findall(".//testcase")
    buses = set()
    for case in cases:
        props = {p.get("name"): p.get("value") for p in case.iter("property")}
        assert props["verdict"] == "fail"
        buses.add((pytester.path / props["run_dir"] / "bus.txt").read_text().splitlines()[0])
    assert len(buses) == 2                                    # each run had a bus of its own
