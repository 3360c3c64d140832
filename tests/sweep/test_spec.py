"""Sweep files: expansion (grid, Monte Carlo, seeds) and bad files (exit 2, the key named)."""
from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from bench.cli import main
from bench.scenario.loader import from_document, load as load_scenario
from bench.scenario.schema import ScenarioError
from bench.sweep.plan import content_hash, expand
from bench.sweep.spec import load, runs_per_scenario
from bench.tomlwrite import dumps
from support.paths import ROOT

DESCENT = ROOT / "sweeps" / "descent.toml"


def sweep_file(tmp_path: Path, body: str, header: str = "") -> Path:
    path = tmp_path / "s.toml"
    path.write_text(f'[sweep]\nname = "t"\nscenarios = ["{DESCENT}"]\nseed = 5\n{header}\n{body}')
    return path


def test_grid_times_seeds_and_ranges(tmp_path):
    sweep = load(sweep_file(tmp_path, '[grid]\n"plant.tether_k" = [0.03, 0.08]\n'
                            'object.mass_kg = { start = 0.1, stop = 0.2, num = 3 }\n', "seeds = 2"))
    plans = expand(sweep)
    assert len(plans) == runs_per_scenario(sweep) == 12
    assert [p.id for p in plans[:2]] == ["descent-0000", "descent-0001"]
    assert sorted({p.varied["object.mass_kg"] for p in plans}) == pytest.approx([0.1, 0.15, 0.2])
    assert plans[0].doc["plant"]["tether_k"] == 0.03 and plans[0].doc["object"]["mass_kg"] == 0.1
    assert len({p.seed for p in plans}) == 12                       # every run its own derived seed
    assert [p.hash for p in expand(load(sweep.path))] == [p.hash for p in plans]   # same file, same runs
    step = load(sweep_file(tmp_path, '[grid]\n"pilot.aim_error_m" = { start = 0.0, stop = 0.03, step = 0.01 }\n'))
    assert [p.varied["pilot.aim_error_m"] for p in expand(step)] == pytest.approx([0.0, 0.01, 0.02, 0.03])


def test_monte_carlo_draws_relative_values_and_set(tmp_path):
    sweep = load(sweep_file(tmp_path, '[set]\n"scenario.duration_s" = 5.0\n[vary]\n'
                            '"plant.m" = { dist = "uniform", min = 0.8, max = 1.2, relative = true }\n'
                            '"sensors.noise_scale" = { dist = "lognormal", median = 1.0, sigma = 0.3 }\n'
                            '"pilot.aim_error_m" = { dist = "truncnormal", mean = 0.02, std = 0.01, '
                            'min = 0.0, max = 0.04 }\n'
                            '"object.x_m" = { dist = "choice", values = [0.1, 0.2] }\n'
                            '"start.yaw_rad" = { dist = "normal", mean = 0.0, std = 0.1 }\n',
                            "runs = 40\nseeds = 1"))
    plans = expand(sweep)
    assert len(plans) == 40
    masses = [p.doc["plant"]["m"] for p in plans]           # the robot's 6 kg (bench/udrobot.toml) +-20 %
    assert 4.8 <= min(masses) < max(masses) <= 7.2 and len(set(masses)) == 40
    assert all(0.0 <= p.varied["pilot.aim_error_m"] <= 0.04 for p in plans)
    assert {p.varied["object.x_m"] for p in plans} == {0.1, 0.2}
    assert all(p.doc["scenario"]["duration_s"] == 5.0 and "scenario.duration_s" not in p.varied for p in plans)


def test_the_resolved_scenario_is_a_scenario_file_that_reruns_the_run(tmp_path):
    plan = expand(load(sweep_file(tmp_path, '[grid]\n"plant.tether_k" = [0.04]\n', "seeds = 1")))[0]
    text = dumps(plan.doc)
    assert tomllib.loads(text) == plan.doc and content_hash(tomllib.loads(text)) == plan.hash
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.info.seed == plan.seed and scenario.plant["tether_k"] == plan.varied["plant.tether_k"]
    assert scenario == from_document(plan.doc, path)


def test_a_suite_keeps_each_scenario_and_its_seed(tmp_path):
    from bench.sweep.spec import suite
    plans = expand(suite([DESCENT, ROOT / "scenarios" / "ball.toml"]))
    assert [(p.scenario, p.seed, p.varied) for p in plans] == [("descent", 1, {}), ("ball", 1, {})]


BAD = {
    # name: (header lines, body, the key named, what is expected)
    "unknown section": ("", "[grids]\n", "[grids]", "unknown section"),
    "no scenarios": ("", "", "[sweep].scenarios", "a scenario file or name"),
    "missing scenario file": ('scenarios = ["nowhere.toml"]', "", "[sweep].scenarios[0]", "an existing scenario file"),
    "unknown sweep key": ("colour = 1", "", "[sweep].colour", "unknown key"),
    "bad seeds": ("seeds = 0", "", "[sweep].seeds", ">= 1"),
    "unknown scenario key": ("", '[grid]\n"plant.nonsense" = [1.0]\n', "[grid].plant.nonsense", "[plant].nonsense"),
    "value out of range": ("", '[grid]\n"object.mass_kg" = [0.1, -1.0]\n', "[grid].object.mass_kg", "> 0"),
    "empty grid list": ("", '[grid]\n"plant.tether_k" = []\n', "[grid].plant.tether_k", "a non-empty list"),
    "range with num and step": ("", '[grid]\n"plant.tether_k" = { start = 0.0, stop = 1.0, num = 3, step = 0.5 }\n',
                                "[grid].plant.tether_k", "exactly one of num or step"),
    "not a dotted key": ("", "[grid]\ntether = [1.0]\n", "[grid].tether", "a dotted scenario key"),
    "unknown distribution": ("runs = 2", '[vary]\n"plant.m" = { dist = "cauchy" }\n', "[vary].plant.m",
                             "dist = 'uniform'"),
    "bad distribution parameter": ("runs = 2", '[vary]\n"plant.m" = { dist = "normal", mean = 6.0, sd = 1.0 }\n',
                                   "[vary].plant.m.sd", "a parameter of normal"),
    "empty uniform": ("runs = 2", '[vary]\n"plant.m" = { dist = "uniform", min = 2.0, max = 1.0 }\n', "[vary].plant.m",
                      "min < max"),
    "vary without runs": ("", '[vary]\n"plant.m" = { dist = "normal", mean = 6.0, std = 0.1 }\n', "[sweep].runs",
                          "Monte Carlo draws"),
    "relative without a base": ("runs = 2", '[vary]\n"pilot.nonsense" = { dist = "uniform", relative = true }\n',
                                "[vary].pilot.nonsense.relative", "a numeric value"),
    "index of no array": ("", '[grid]\n"faults.3.start_s" = [1.0]\n', "[grid].faults.3.start_s", "an index"),
    "requirement with two limits": ("", '[[require]]\nmetric = "rmse_depth_m"\np95_max = 0.1\nmean_max = 0.1\n',
                                    "[[require]][0]", "exactly one of pass_rate_min"),
    "requirement unknown key": ("", '[[require]]\nbound = "x"\npass_rate = 0.9\n', "[[require]][0].pass_rate",
                                "one of"),
    "requirement bad rate": ("", '[[require]]\npass_rate_min = 1.5\n', "[[require]][0].pass_rate_min", "<= 1"),
    "statistic without metric": ("", '[[require]]\np95_max = 0.1\n', "[[require]][0].metric", "the metric"),
    "requirement of no bound": ("", '[[require]]\nbound = "depth RMS eror"\npass_rate_min = 0.9\n',
                                "[[require]][0].bound", "the name of a [[bounds]] of the scenario descent"),
    "requirement of no scenario": ("", '[[require]]\nscenario = "bottle"\npass_rate_min = 0.9\n',
                                   "[[require]][0].scenario", "one of the sweep's scenarios: descent"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_sweep_file_exits_2_naming_the_key(case, tmp_path, capsys):
    header, body, key, expected = BAD[case]
    path = sweep_file(tmp_path, body, header)
    if case == "no scenarios":
        path.write_text('[sweep]\nname = "t"\n')
    elif case == "missing scenario file":
        path.write_text(f'[sweep]\nname = "t"\n{header}\n')
    with pytest.raises(ScenarioError) as info:
        expand(load(path))
    assert info.value.key == key and expected in str(info.value), str(info.value)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "-q"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and key in err and expected in err
    assert not (tmp_path / "out").exists()                     # nothing ran


def test_resume_needs_the_sweep_folder(tmp_path, capsys):
    path = sweep_file(tmp_path, "")
    assert main(["sweep", str(path), "--resume", "-q"]) == 2
    assert "--resume needs --out" in capsys.readouterr().err
