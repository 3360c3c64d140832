"""The wheel carries what an installed bench needs: every module, the shipped scenarios and
the FMU sources, so that ``bench run ball`` and ``bench build`` work without the repository."""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from bench import shipped
from bench.scenario import resolve_scenario, scenarios_dir
from support.paths import ROOT


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    result = subprocess.run([sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation",
                             "-q", "-w", str(out)], capture_output=True, text=True, timeout=240)
    assert result.returncode == 0, result.stderr
    (path,) = out.glob("udrobot_bench-*.whl")
    return path


def test_pyproject_lists_every_package_of_bench():
    """setuptools would ship a package missing from the list as data files of its parent (so the wheel test
    above still finds its modules) and warn: the list is the package tree."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    tree = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "bench").rglob("__init__.py")}
    assert {p for p in listed if not p.startswith("bench._shipped")} == tree


def repository_files(folder: str, pattern: str) -> set[str]:
    return {p.relative_to(ROOT / folder).as_posix() for p in (ROOT / folder).glob(pattern) if p.is_file()}


def test_the_wheel_holds_every_module_the_scenarios_and_the_fmu_sources(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "bench").rglob("*.py")}
    assert modules - names == set()
    assert {"bench/report/report.html", "bench/report/tsplot.js", "bench/udrobot.toml",
            "bench/calibration/shipped.json"} <= names                                          # package data
    scenarios = repository_files("scenarios", "**/*.toml")
    assert {"ball.toml", "bottle.toml", "plant.toml", "faults/esc_dead.toml"} <= scenarios
    assert {f"bench/_shipped/scenarios/{s}" for s in scenarios} <= names
    sources = repository_files("fmus", "**/*")
    assert {"UDrobot/model.c", "UDrobot/modelDescription.xml", "framework/fmi2Functions.c"} <= sources
    assert {f"bench/_shipped/fmus/{s}" for s in sources} <= names


def test_an_unpacked_wheel_resolves_ball_and_builds_the_fmu(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("from bench.scenario import resolve_scenario; from bench.scenario.loader import load; "
            "from bench.fmu.build import build, sources_dir; "
            "p = resolve_scenario('ball'); print(p); print(load(p).name); print(sources_dir()); "
            f"print(build({str(tmp_path / 'fmu')!r}))")
    env = dict(os.environ, PYTHONPATH=str(site))
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    ball, name, sources, fmu = result.stdout.splitlines()
    assert Path(ball) == site / "bench" / "_shipped" / "scenarios" / "ball.toml" and name == "ball"
    assert Path(sources) == site / "bench" / "_shipped" / "fmus"
    assert Path(fmu) == tmp_path / "fmu" / "UDrobot.fmu"
    assert "binaries/" in " ".join(zipfile.ZipFile(fmu).namelist())       # compiled from the wheel's sources


def test_resolve_scenario_in_the_checkout(tmp_path):
    assert scenarios_dir() == ROOT / "scenarios" == shipped.folder("scenarios")
    assert resolve_scenario("ball") == ROOT / "scenarios" / "ball.toml"
    assert resolve_scenario("faults/esc_dead") == ROOT / "scenarios" / "faults" / "esc_dead.toml"
    mine = tmp_path / "mine.toml"
    assert resolve_scenario(str(mine)) == mine                  # a path is a path, even if missing
    assert resolve_scenario("nothing-like-it") == Path("nothing-like-it")
