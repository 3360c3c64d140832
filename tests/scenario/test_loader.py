"""Scenario files: the shipped ones load; malformed ones name the file, the key and what was expected."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from bench.scenario import scenarios_dir
from bench.scenario.loader import load
from bench.scenario.schema import ScenarioError

BALL = (scenarios_dir() / "ball.toml").read_text()


@pytest.mark.parametrize("name", ["ball", "bottle", "plant"])
def test_shipped_scenarios_load(name):
    s = load(scenarios_dir() / f"{name}.toml")
    assert s.name == name
    assert s.object.name == name
    assert s.floor_depth_m == pytest.approx(1.8)          # the objects lay 1.8 m deep
    metrics = {b.metric for b in s.bounds}
    assert {"rmse_depth_m", "rmse_pitch_rad", "rmse_roll_rad", "rmse_yaw_rad"} <= metrics
    assert all(b.unit for b in s.bounds)


def test_the_limits_are_the_top_of_the_band_around_the_paper_rms_errors():
    """Section 6: 1.3 x the pool RMS errors are the upper limits of each procedure."""
    paper = {"ball": (0.0432, 0.0133, 0.0407, 0.3474), "bottle": (0.0822, 0.0527, 0.0659, 0.3323),
             "plant": (0.1572, 0.0728, 0.061, 0.5164)}
    for name, values in paper.items():
        bounds = {b.metric: b.max for b in load(scenarios_dir() / f"{name}.toml").bounds}
        got = tuple(bounds[m] for m in ("rmse_depth_m", "rmse_pitch_rad", "rmse_roll_rad", "rmse_yaw_rad"))
        assert got == tuple(round(1.3 * v, 4) for v in values)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "broken.toml"
    path.write_text(text)
    return path


def edit(old: str, new: str) -> str:
    assert old in BALL, old
    return BALL.replace(old, new, 1)


CASES = [
    # (description, document, key that must be named, words of the expectation)
    ("missing key", edit('mass_kg = 0.121\n', ''), "[object].mass_kg", "missing"),
    ("unknown key", edit('[object]\n', '[object]\ncolour = "red"\n'), "[object].colour", "unknown key"),
    ("unknown section", BALL + "\n[weather]\nwind = 3\n", "[weather]", "unknown section"),
    ("wrong type", edit('mass_kg = 0.121', 'mass_kg = "heavy"'), "[object].mass_kg", "a number"),
    ("negative mass", edit('mass_kg = 0.121', 'mass_kg = -0.121'), "[object].mass_kg", "> 0"),
    ("object outside the pool", edit('x_m = 0.2\n', 'x_m = 7.0\n'), "[object].x_m", "inside the pool"),
    ("start below the floor", edit('depth_m = 0.10', 'depth_m = 2.5'), "[start].depth_m", "above the floor"),
    ("carry depth below the floor", edit('carry_depths_m = [1.0, 0.5, 1.0, 0.6]', 'carry_depths_m = [1.0, 2.5]'),
     "[pilot].carry_depths_m[1]", "above the floor"),
    ("bound min > max", edit('min = 1\nmax = 6', 'min = 7\nmax = 6'), "[[bounds]][5].min", "min <= max"),
    ("wrong unit", edit('unit = "m/s"', 'unit = "km/h"'), "[[bounds]][7].unit", "'m/s'"),
    ("unknown metric", edit('metric = "rmse_yaw_rad"', 'metric = "rmse_heading"'), "[[bounds]][3].metric", "one of"),
    ("bound without limit", edit('max = 0.4516', ''), "[[bounds]][3]", "max, min or both"),
    ("bad bound parameter", edit('metric = "carry_distance_m"\n',
                                 'metric = "carry_distance_m"\nparams = { colour = 1.0 }\n'),
     "[[bounds]][6].params.colour", "a parameter of carry_distance_m"),
    ("unknown plant parameter", edit('floor_depth = 1.8', 'floor_depht = 1.8'), "[plant].floor_depht", "unknown key"),
    ("non-positive plant mass", edit('floor_depth = 1.8', 'floor_depth = 1.8\nm = 0.0'), "[plant].m", "> 0"),
    ("sensor faster than the step", edit('ahrs_rate_hz = 100.0', 'ahrs_rate_hz = 400.0'), "[sensors].ahrs_rate_hz",
     "communication rate"),
    ("vector of the wrong length", edit('noise_scale = 1.0', 'noise_scale = 1.0\ngyro_bias_radps = [0.0, 0.1]'),
     "[sensors].gyro_bias_radps", "a list of 3 numbers"),
    ("unknown fault kind", BALL + '\n[[faults]]\nkind = "lightning"\nstart_s = 3.0\n', "[[faults]][0].kind", "one of"),
    ("fault after the end", BALL + '\n[[faults]]\nkind = "esc_dead"\nstart_s = 900.0\n', "[[faults]][0].start_s",
     "before the end"),
    ("duplicate bound names", edit('name = "pitch RMS error"', 'name = "depth RMS error"'), "[[bounds]][1].name",
     "not used by another bound"),
    ("not TOML", "this is = = not toml", "(file)", "valid TOML"),
]


@pytest.mark.parametrize("what, text, key, expected", CASES, ids=[c[0] for c in CASES])
def test_malformed_scenario_names_file_key_and_expectation(tmp_path, what, text, key, expected):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {key}: expected"), message
    assert expected in message, message
    assert info.value.key == key


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=re.escape(f"{tmp_path / 'nope.toml'}: (file): expected an existing")):
        load(tmp_path / "nope.toml")


def test_with_seed_changes_only_the_seed():
    s = load(scenarios_dir() / "ball.toml")
    t = s.with_seed(99)
    assert t.info.seed == 99 and t.info.duration_s == s.info.duration_s and t.bounds == s.bounds
