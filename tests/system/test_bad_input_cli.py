"""Bad input to ``bench run``: exit status 2 and one message naming the file, the key (or
what is missing) and what was expected, before any run starts.

Scenario files: mutations of a fault scenario (missing, unknown, mistyped, wrong unit,
out of range).  FMUs through ``--fmu``: missing, not an FMU, without a needed variable.
"""
from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path

import pytest

from bench.cli import main
from bench.fmu import ensure_built
from support.paths import ROOT

FAULTS = ROOT / "scenarios" / "faults"
BASE = (FAULTS / "bus_drop.toml").read_text()


def run_cli(capsys, *argv) -> tuple[int, str]:
    status = main(["run", *map(str, argv), "-q"])
    err = capsys.readouterr().err
    return status, err


def edited(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    assert BASE.count(old) >= 1, old
    path = tmp_path / "bad.toml"
    path.write_text(BASE.replace(old, new, count))
    return path


SCENARIO_CASES = {
    # name: (old text, new text, key named in the message, what it says was expected)
    "missing key": ("mass_kg = 0.121\n", "", "[object].mass_kg", "a number > 0 (kg) (missing key)"),
    "missing section key": ('[scenario]\nname = "bus_drop"\n', "[scenario]\n", "[scenario].name", "missing key"),
    "unknown key": ("drag_Kq = 1.4\n", "drag_Kq = 1.4\ncolour = \"red\"\n", "[object].colour", "unknown key"),
    "unknown section": ("[pilot]", "[pilots]", "[pilots]", "unknown section"),
    "wrong type": ("duration_s = 16.0", 'duration_s = "sixteen"', "[scenario].duration_s", "a number >= 1 <= 7200 (s)"),
    "boolean for a number": ("x_m = 0.2\ny_m = 0.1\ndepth_m", "x_m = true\ny_m = 0.1\ndepth_m", "[start].x_m",
                             "a number (m)"),
    "wrong unit": ('unit = "m"\nmax = 0.03', 'unit = "cm"\nmax = 0.03', "[[bounds]][0].unit",
                   "'m' (the unit of rmse_depth_m)"),
    "negative mass": ("mass_kg = 0.121", "mass_kg = -0.121", "[object].mass_kg", "a number > 0 (kg)"),
    "start below the floor": ("depth_m = 1.5", "depth_m = 2.5", "[start].depth_m", "a depth above the floor (< 1.8 m)"),
    "object taller than the pool": ("height_m = 0.06", "height_m = 2.0", "[object].height_m", "an object that fits"),
    "outside the pool": ("x_m = 0.2\ny_m = 0.1\nadded", "x_m = 7.0\ny_m = 0.1\nadded", "[object].x_m",
                         "a position inside the pool"),
    "bound min > max": ("max = 0.03\n", "max = 0.03\nmin = 0.5\n", "[[bounds]][0].min", "min <= max (0.03)"),
    "unknown metric": ('metric = "rmse_depth_m"', 'metric = "rmse_depht_m"', "[[bounds]][0].metric", "one of "),
    "unknown fault kind": ('kind = "bus_drop"', 'kind = "bus_dorp"', "[[faults]][0].kind", "one of bus_corrupt"),
    "fault rate above 1": ("rate = 0.1", "rate = 1.5", "[[faults]][0].rate", "a number >= 0 <= 1 (1)"),
    "fault parameter of another kind": ("rate = 0.1", "rate = 0.1\nnode = \"esc1\"", "[[faults]][0].node",
                                        "unknown key"),
    "fault after the end": ("start_s = 10.0", "start_s = 99.0", "[[faults]][0].start_s", "a time before the end"),
    "faults not an array": ("[[faults]]", "[faults]", "[[faults]]", "an array of tables"),
    "unknown plant parameter": ("floor_depth = 1.8", "floor_depth = 1.8\nmass = 3.0", "[plant].mass",
                                "a parameter of bench/udrobot.toml"),
    "negative plant parameter": ("floor_depth = 1.8", "floor_depth = -1.8", "[plant].floor_depth", "a number > 0 (m)"),
    "not TOML": ("[scenario]", "[scenario", "(file)", "valid TOML"),
}


@pytest.mark.parametrize("case", SCENARIO_CASES)
def test_bad_scenario_gives_status_2_and_one_message_naming_file_key_and_expectation(capsys, tmp_path, case):
    old, new, key, expected = SCENARIO_CASES[case]
    path = edited(tmp_path, old, new)
    status, err = run_cli(capsys, path, "--out", tmp_path / "run")
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"bench: error: {path}: {key}: expected "), lines[0]
    assert expected in lines[0]
    assert not (tmp_path / "run").exists()               # nothing ran


def test_missing_scenario_file(capsys, tmp_path):
    status, err = run_cli(capsys, tmp_path / "nowhere.toml")
    assert status == 2 and f"{tmp_path / 'nowhere.toml'}: (file): expected an existing scenario file" in err


# ---------------------------------------------------------------------- FMUs
@pytest.fixture(scope="module")
def real_fmu() -> Path:
    return ensure_built()


def fmu_without(tmp_path: Path, real: Path, variable: str) -> Path:
    """A copy of the plant FMU whose modelDescription.xml calls ``variable`` something else."""
    out = tmp_path / "Crippled.fmu"
    with zipfile.ZipFile(real) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                text, n = re.subn(f'name="{variable}"', f'name="{variable}_renamed"', data.decode())
                assert n == 1
                data = text.encode()
            dst.writestr(item, data)
    return out


def fmu_error(capsys, tmp_path, fmu: Path) -> str:
    status, err = run_cli(capsys, FAULTS / "bus_drop.toml", "--out", tmp_path / "run", "--fmu", fmu)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"bench: error: {fmu}: "), err
    assert not (tmp_path / "run" / "controller.log").exists()          # no controller was started
    return lines[0]


def test_missing_fmu_file(capsys, tmp_path):
    assert "no such FMU file" in fmu_error(capsys, tmp_path, tmp_path / "Missing.fmu")


@pytest.mark.parametrize("content", [b"not a zip at all", b"PK\x05\x06" + b"\0" * 18])
def test_a_file_that_is_not_an_fmu(capsys, tmp_path, content):
    path = tmp_path / "Fake.fmu"
    path.write_bytes(content)
    assert "not an FMU" in fmu_error(capsys, tmp_path, path)


@pytest.mark.parametrize("variable", ["n3", "z", "payload_m"])
def test_an_fmu_without_a_variable_the_bench_needs(capsys, tmp_path, real_fmu, variable):
    message = fmu_error(capsys, tmp_path, fmu_without(tmp_path, real_fmu, variable))
    assert message.endswith(f"not a UDrobot plant FMU, missing variables: {variable}")


def test_the_real_fmu_through_the_option_runs(capsys, tmp_path, real_fmu):
    status, _ = run_cli(capsys, FAULTS / "gripper_fail_close.toml", "--out", tmp_path / "run", "--fmu", real_fmu)
    assert status == 0                                   # it ran: the fault fails the grasp bound, as expected
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["verdict"] == "fail"
