"""The pool models in a run: what acts is recorded (telemetry, summary.json), and a run whose models are
all off (the ideal profile) is the run without [pool.*], byte for byte."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.cosim.runner import RunOptions, run_scenario
from bench.telemetry.table import Telemetry
from bench.scenario.pool.water import MODELS as WATER
from support.pool import scenario

SECONDS = 5.0


def run(s, out: Path) -> dict:
    return run_scenario(s, RunOptions(out_dir=out, progress=False, report=False, table=False)).summary


@pytest.fixture(scope="module")
def pooled(tmp_path_factory):
    out = tmp_path_factory.mktemp("pooled")
    s = scenario("ball", pool={name: {} for name in WATER}, **{"scenario.duration_s": SECONDS})
    return run(s, out), Telemetry.load(out / "telemetry.csv")


def test_the_summary_lists_the_models_that_acted_with_their_parameters_and_sources(pooled):
    summary, _ = pooled
    models = summary["pool_models"]
    assert models["profile"] == "pool" and sorted(models["active"]) == sorted(WATER)
    assert models["active"]["tether"]["source"] == "assumed: test"
    assert models["active"]["power"]["speed_exponent"] == pytest.approx(0.6034)
    assert summary["counters"]["pool"]["supply_min_V"] < 16.0
    assert summary["error"] is None


def test_the_telemetry_records_the_force_the_moment_and_the_supply_voltage(pooled):
    _, telemetry = pooled
    assert len(telemetry) == round(SECONDS / 0.01)
    force = np.stack([telemetry[f"F_ext_{a}_N"] for a in "xyz"])
    moment = np.stack([telemetry[f"M_ext_{a}_Nm"] for a in "xyz"])
    assert np.all(np.abs(force).max(axis=1) > 1e-3) and np.all(np.abs(moment).max(axis=1) > 1e-5)
    volts = np.asarray(telemetry["supply_voltage_V"])
    assert volts.min() < 16.0 and volts.max() <= 16.0
    np.testing.assert_allclose(telemetry["esc1_voltage_V"], volts, atol=0.01)   # what the ESCs report


def test_the_ideal_profile_is_the_run_without_pool_models_byte_for_byte(tmp_path):
    none = scenario("ball", **{"scenario.duration_s": SECONDS})
    ideal = scenario("ball", pool={name: {} for name in WATER},
                     **{"scenario.duration_s": SECONDS, "scenario.profile": "ideal"})
    summary = run(ideal, tmp_path / "ideal")
    run(none, tmp_path / "none")
    for name in ("telemetry.csv", "bus.log"):
        assert (tmp_path / "ideal" / name).read_bytes() == (tmp_path / "none" / name).read_bytes(), name
    assert json.loads((tmp_path / "ideal" / "summary.json").read_text())["pool_models"]["active"] == {}
    assert summary["pool_models"]["profile"] == "ideal" and "pool" not in summary["counters"]


def test_a_robot_started_against_a_wall_is_pushed_back_inside_and_the_run_counts_the_contact(tmp_path):
    """[pool.walls] in a run: started 0.14 m past the line where its disc meets the wall x = 2 m, the
    robot is pushed inside (the FMU moves it through F_ext) and summary.json says how long it touched."""
    walls = {"hull_radius_m": 0.24}
    s = scenario("ball", pool={"walls": walls}, **{"scenario.duration_s": 4.0, "start.x_m": 1.9, "start.y_m": 0.0})
    summary = run(s, tmp_path)
    x = np.asarray(Telemetry.load(tmp_path / "telemetry.csv")["x_m"])
    contact_line = 2.0 - walls["hull_radius_m"]
    assert x.max() <= 1.9 + 1e-6 and x[-1] < contact_line + 0.01 and x[-1] < x[0] - 0.1
    assert 0.0 < summary["counters"]["pool"]["wall_contact_s"] < 4.0
