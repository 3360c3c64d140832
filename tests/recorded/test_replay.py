"""bench replay on logs the bench made: small residuals with the robot's own values, larger with a wrong one."""
from __future__ import annotations

import json

import pytest

from bench import api, params
from bench.cli import main
from bench.recorded.recording import from_telemetry, load_telemetry
from bench.recorded.replay import Replay

from support.known_logs import TRUTH

#: the logs (three 90 s ball runs) and the fits take minutes on a loaded 2-core machine
pytestmark = pytest.mark.timeout(1800)

HORIZON_S = 2.0


def replay_rms(log, overrides, fmu_path) -> dict[str, float]:
    scenario = api.load("ball", {**TRUTH, **overrides})
    rec = from_telemetry(load_telemetry(log), params.load().values("esc"))
    return Replay(scenario, HORIZON_S, fmu_path).predict(rec).residual_rms()


@pytest.fixture(scope="module")
def own(known_logs, fmu_path):
    return replay_rms(known_logs[1], {}, fmu_path)


def test_the_robots_own_values_leave_what_the_pool_adds_unknown(own):
    # The replay leaves out the pool's random current: its heave force (1 sigma down_std_N) over a horizon
    # moves the robot at most 1/2 (3 sigma / (m + Z_wdot)) T^2 from the prediction; the depth sensor adds
    # its noise (3 sigma of depth_noise Pa).  The RMS over the horizon is below the end's bound.
    scenario = api.load("ball")
    plant = params.load().values("plant")
    sigma_N = scenario.pool.get("current").down_std_N
    noise_m = params.load().values("sensors")["depth_noise"] / (plant["rho"] * plant["g"])
    bound = 0.5 * 3 * sigma_N / (plant["m"] + plant["Z_wdot"]) * HORIZON_S ** 2 + 3 * noise_m
    assert own["depth_m"] < bound, (own, bound)
    assert all(v == v for v in own.values())                         # every signal predicted somewhere


def test_a_wrong_value_gives_larger_residuals(known_logs, own, fmu_path):
    thrust = replay_rms(known_logs[1], {"plant.K_f": 1.2 * TRUTH["plant.K_f"]}, fmu_path)
    assert thrust["depth_m"] > 2 * own["depth_m"], (thrust, own)
    roll = replay_rms(known_logs[1], {"pool.mass.com_y_m": 0.005}, fmu_path)     # the ball's -0.0024 m
    assert roll["roll_rad"] > 2 * own["roll_rad"] and roll["p_radps"] > own["p_radps"], (roll, own)


def test_bench_replay_writes_its_files(known_logs, tmp_path, fmu_path, capsys):
    sets = [arg for key, value in TRUTH.items() for arg in ("--set", f"{key}={value}")]
    status = main(["replay", str(known_logs[1]), "--scenario", "ball", *sets, "--out", str(tmp_path / "r"),
                   "--fmu", str(fmu_path)])
    assert status == 0
    doc = json.loads((tmp_path / "r" / "replay.json").read_text())
    assert set(doc["residual_rms"]) == {"depth_m", "roll_rad", "pitch_rad", "yaw_rad", "p_radps", "q_radps",
                                        "r_radps"}
    assert doc["horizon_s"] == 2.0 and len(doc["segments"]) >= 40
    assert (tmp_path / "r" / "report.html").stat().st_size > 10_000
    assert (tmp_path / "r" / "replay_roll_rad.png").is_file()
    assert "residual RMS" in capsys.readouterr().out


def test_a_log_without_sensors_is_refused_naming_what_is_missing(tmp_path, known_logs, capsys):
    text = known_logs[1].read_text().splitlines()
    header = text[0].split(",")
    keep = [i for i, name in enumerate(header) if not name.startswith("ahrs_")]
    (tmp_path / "no-ahrs.csv").write_text("\n".join(",".join(row.split(",")[i] for i in keep) for row in text) + "\n")
    status = main(["replay", str(tmp_path / "no-ahrs.csv"), "--scenario", "ball", "--out", str(tmp_path / "r")])
    assert status == 2
    assert "ahrs_roll_rad" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
