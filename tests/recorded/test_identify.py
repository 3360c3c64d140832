"""bench identify on logs the bench made with known values: recovery, coverage, unidentifiable and bad keys."""
from __future__ import annotations

import json

import pytest

from bench import api, params
from bench.cli import main
from bench.recorded.identify import Problem, identify
from bench.recorded.keys import fit_keys
from bench.recorded.recording import from_telemetry, load_telemetry
from bench.scenario.loader import read_document
from bench.scenario.resolve import resolve_scenario
from bench.sweep.engines import LocalPool

from support.known_logs import SEEDS, TRUTH

#: the logs (three 90 s ball runs) and the fits take minutes on a loaded 2-core machine
pytestmark = pytest.mark.timeout(1800)

#: Tolerances of the estimates (90 s logs, two keys): a fifth of the buoyancy's offset from the ball's 0 N,
#: and a fifth of the thrust coefficient's from the ball's 4.1e-6 N/rpm2.
TOLERANCE = {"pool.mass.buoyancy_N": 0.3, "plant.K_f": 0.08e-6}


def fit(logs, keys, fmu_path) -> dict:
    """identify's document for ``keys`` fitted to ``logs``, from the shipped ball's values."""
    path = resolve_scenario("ball")
    scenario = api.load(path)
    esc = params.load().values("esc")
    recs = tuple(from_telemetry(load_telemetry(log), esc) for log in logs)
    problem = Problem(recs, read_document(path), str(path), tuple(keys), 2.0, str(fmu_path))
    with LocalPool(2) as pool:
        return identify(problem, fit_keys(scenario, keys), pool, progress=lambda line: None)


@pytest.fixture(scope="module")
def fits(known_logs, fmu_path) -> dict[int, dict]:
    return {seed: fit([known_logs[seed]], list(TRUTH), fmu_path) for seed in SEEDS}


def test_identify_recovers_the_known_values_over_seeds(fits):
    for seed, doc in fits.items():
        for key, truth in TRUTH.items():
            p = doc["parameters"][key]
            assert p["identifiable"], (seed, key, p)
            assert abs(p["value"] - truth) < TOLERANCE[key], (seed, key, p["value"], truth)
            assert p["initial"] != truth
        after, before = doc["residual_rms_after"], doc["residual_rms_before"]
        assert after["depth_m"] < before["depth_m"], (seed, before, after)


def test_the_95_percent_intervals_cover_the_truth(fits):
    # 3 logs x 2 keys = 6 intervals; with a true coverage of 95 %, 4 or more hold the truth with
    # probability 0.998 (binomial), so fewer than 4 says the intervals are too narrow
    held = [doc["parameters"][key]["ci95"][0] <= truth <= doc["parameters"][key]["ci95"][1]
            for doc in fits.values() for key, truth in TRUTH.items()]
    assert sum(held) >= 4, held


def test_identify_json_has_the_issues_form(fits):
    doc = json.loads(json.dumps(fits[SEEDS[0]]))
    for p in doc["parameters"].values():
        assert {"value", "initial", "ci95"} <= set(p) and p["ci95"][0] < p["value"] < p["ci95"][1]
    assert set(doc["residual_rms_before"]) == set(doc["residual_rms_after"]) == {
        "depth_m", "roll_rad", "pitch_rad", "yaw_rad", "p_radps", "q_radps", "r_radps"}


def test_a_key_the_log_cannot_identify_gets_no_value(known_logs, fmu_path):
    # the current's strength acts only through what the replay leaves out (random): no effect on the residuals
    doc = fit([known_logs[SEEDS[0]]], ["pool.current.north_std_N", "pool.mass.buoyancy_N"], fmu_path)
    current = doc["parameters"]["pool.current.north_std_N"]
    assert current["identifiable"] is False and "value" not in current and "do not change" in current["reason"]
    assert doc["parameters"]["pool.mass.buoyancy_N"]["identifiable"] is True


@pytest.mark.parametrize("key, named", [("plant.nope", "nope"), ("pool.mass.source", "source"),
                                        ("pool.walls.nope", "nope"), ("object.mass_kg", "object.mass_kg")])
def test_a_bad_key_exits_2_naming_it(known_logs, tmp_path, key, named, capsys):
    status = main(["identify", str(known_logs[SEEDS[0]]), "--scenario", "ball", "--fit", key,
                   "--out", str(tmp_path / "id")])
    assert status == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "id").exists()
