"""The pool's sensor models in whole runs (real FMU, controller process, bus): off changes nothing, on repeats.

- no [pool.*], the three declared with enabled = false, and the three on under profile "ideal" record the same
  telemetry and bus log, byte for byte (a model off is the sensor of before);
- the three on: the same seed gives the same files, the controller still answers every AHRS sample
  (the lockstep contract with [pool.latency]), the sensed attitude is noisier than the true one.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.cosim.runner import RunOptions, run_scenario
from bench.telemetry.table import Telemetry
from bench.scenario.loader import load
from bench.scenario.resolve import resolve_scenario

DURATION_S = 20.0
MODELS = ("ahrs", "depth_sensor", "latency")
ON = {f"pool.{name}.source": "assumed: test" for name in MODELS}


def run(out: Path, **overrides) -> Path:
    # "pool": {} first: the ball's own [pool.*] (bench/pool) are not what these runs compare
    scenario = load(resolve_scenario("ball"), overrides={"scenario.duration_s": DURATION_S, "pool": {}, **overrides})
    run_scenario(scenario, RunOptions(out_dir=out, progress=False, report=False))
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("pool-sensing")
    return {
        "none": run(root / "none"),
        "off": run(root / "off", **ON, **{f"pool.{name}.enabled": False for name in MODELS}),
        "ideal": run(root / "ideal", **ON, **{"scenario.profile": "ideal"}),
        "on": run(root / "on", **ON),
        "on again": run(root / "on-again", **ON),
    }


def files(run_dir: Path) -> tuple[bytes, bytes]:
    return (run_dir / "telemetry.csv").read_bytes(), (run_dir / "bus.log").read_bytes()


def test_models_off_record_exactly_what_a_run_without_them_records(runs):
    assert len(files(runs["none"])[0].splitlines()) == 1 + int(DURATION_S / 0.01)
    assert files(runs["off"]) == files(runs["none"])
    assert files(runs["ideal"]) == files(runs["none"])


def test_models_on_repeat_byte_for_byte_and_change_the_run(runs):
    assert files(runs["on"]) == files(runs["on again"])
    assert files(runs["on"])[0] != files(runs["none"])[0]


def test_with_latency_the_controller_still_answers_every_ahrs_sample(runs):
    counters = json.loads((runs["on"] / "summary.json").read_text())["counters"]
    assert counters["samples_sent"] == int(DURATION_S / 0.01)
    assert counters["commands_received"] == counters["samples_sent"]


def test_the_sensed_attitude_carries_the_pool_noise_and_the_summary_says_which_signal(runs):
    def noise(name: str) -> float:
        t = Telemetry.load(runs[name] / "telemetry.csv")
        return float(np.std(t.ahrs_pitch_rad - t.pitch_rad))

    assert noise("on") > 3.0 * noise("none")
    metrics = json.loads((runs["on"] / "summary.json").read_text())["metrics"]
    assert metrics["signals"] == {"rmse": "true", "rmse_sensed": "sensed", "depth_steps": "true"}
    assert metrics["rmse_sensed"]["pitch_rad"] > metrics["rmse"]["pitch_rad"]
    bound = json.loads((runs["on"] / "summary.json").read_text())["bounds"][0]
    assert bound["metric"] == "rmse_depth_m" and "signal = sensed" in bound["doc"]     # as the ball declares it
