"""--set-file FILE: a TOML of scenario keys, flattened, applied before --set; errors name the set-file."""
from __future__ import annotations

from pathlib import Path

import pytest

from bench import api
from bench.cli import main
from bench.scenario.schema import ScenarioError
from bench.scenario.setfile import load_set_file

IDENTIFIED = """\
[pool.mass]
buoyancy_N = 4.2
com_y_m = -0.006
[plant]
K_qw = 13.1
"""
SMOKE = str(Path(__file__).resolve().parents[2] / "sweeps" / "smoke.toml")


@pytest.fixture
def set_file(tmp_path):
    path = tmp_path / "identified.toml"
    path.write_text(IDENTIFIED)
    return path


def test_tables_flatten_into_dotted_keys_in_the_files_order(set_file):
    assert load_set_file(set_file) == {"pool.mass.buoyancy_N": 4.2, "pool.mass.com_y_m": -0.006, "plant.K_qw": 13.1}


def test_the_keys_reach_the_scenario(set_file):
    plain, s = api.load("ball"), api.load("ball", set_file=set_file)
    assert s.plant["K_qw"] == 13.1 and "K_qw" not in plain.plant
    assert s.plant["tether_bias"] == plain.plant["tether_bias"]          # the scenario's other keys stay
    mass = dict(s.pool.models)["mass"]
    assert (mass.buoyancy_N, mass.com_y_m) == (4.2, -0.006)
    assert mass.payload_y_m == dict(plain.pool.models)["mass"].payload_y_m


def test_set_comes_after_the_set_file(set_file):
    s = api.load("ball", {"plant.K_qw": 20.0, "pool.mass.buoyancy_N": 1.0}, set_file=set_file)
    assert s.plant["K_qw"] == 20.0
    assert dict(s.pool.models)["mass"].buoyancy_N == 1.0
    assert dict(s.pool.models)["mass"].com_y_m == -0.006


@pytest.mark.parametrize("text, key, expected", [
    ("[plant]\nno_such_parameter = 1.0\n", "plant.no_such_parameter", "a parameter of bench/udrobot.toml"),
    ("[pool.mass]\ncom_y_m = 0.5\n", "pool.mass.com_y_m", "a number"),
    ("[plant]\nK_qw = \"soft\"\n", "plant.K_qw", "a number"),
    ("[robot]\nm = 6.0\n", "[robot]", "a scenario section"),
    ("[plant\nK_qw = 1\n", "(file)", "valid TOML"),
    ("# nothing\n", "(file)", "at least one scenario key"),
])
def test_a_bad_set_file_names_itself_the_key_and_what_was_expected(tmp_path, text, key, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        api.load("ball", set_file=path)
    assert info.value.path == str(path)                 # the set-file, not scenarios/ball.toml
    assert info.value.key == key
    assert expected in info.value.expected


def test_a_bad_set_key_fixed_by_a_later_set_is_no_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[pool.mass]\ncom_y_m = 0.5\n")
    assert dict(api.load("ball", {"pool.mass.com_y_m": 0.01}, set_file=path).pool.models)["mass"].com_y_m == 0.01


@pytest.mark.parametrize("command", [["run", "ball"], ["sweep", SMOKE], ["calibrate", "--seeds", "1"]])
def test_the_commands_exit_2_naming_the_set_file(tmp_path, capsys, command):
    path = tmp_path / "bad.toml"
    path.write_text("[plant]\nK_f = -3.0\n")
    assert main([*command, "--set-file", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: plant.K_f: expected a number > 0" in err
    assert not (tmp_path / "out").exists()                # nothing written


def test_a_missing_set_file_exits_2(tmp_path, capsys):
    assert main(["run", "ball", "--set-file", str(tmp_path / "none.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "none.toml: (file): expected an existing set-file" in capsys.readouterr().err


def test_a_sweep_sets_the_set_file_under_its_own_set(tmp_path, monkeypatch, set_file):
    from bench.sweep import runner
    from bench.sweep.plan import expand
    from bench.sweep.runner import SweepOutcome

    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(f'[sweep]\nname = "s"\nscenarios = ["{api.load("ball").path}"]\nseeds = 2\n'
                          '[set]\n"plant.K_qw" = 20.0\n"scenario.duration_s" = 10.0\n')
    seen = []
    monkeypatch.setattr(runner, "run_sweep", lambda sweep, options: seen.append(sweep) or SweepOutcome(0, tmp_path, {}))
    assert main(["sweep", str(sweep_file), "--set-file", str(set_file), "-q"]) == 0
    docs = [plan.doc for plan in expand(seen[0])]
    assert len(docs) == 2
    for doc in docs:
        assert doc["plant"]["K_qw"] == 20.0                           # the sweep's [set] over the set-file
        assert doc["pool"]["mass"]["buoyancy_N"] == 4.2 and doc["pool"]["mass"]["com_y_m"] == -0.006
