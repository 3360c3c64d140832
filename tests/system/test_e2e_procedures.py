"""The three procedures of the paper, end to end: real FMU, real controller process, real frames.

Each run's bounds are the scenario's (1.3 x the pool RMS errors of Section 6 and the
procedure checks), computed from the recorded telemetry; the test asserts the
verdict and that the recorded files say the same thing as the summary.  The runs use the
``ideal`` profile (every [pool.*] model off): a controller regression test, whose verdict
does not hang on the pool's random disturbances; the pool profile is judged over seeds
(``bench calibrate``, docs/calibration.md).
"""
from __future__ import annotations

import json
import math
import os

import pytest

from bench.canbus.bus import BusSpec
from bench.cosim.runner import RunOptions, run_scenario
from bench.telemetry.table import Telemetry
from bench.scenario import scenarios_dir
from bench.scenario.loader import load

pytestmark = pytest.mark.e2e


@pytest.mark.timeout(1500)    # the bottle and the plant fly 920-960 s: about 30 s idle, 5 min on a loaded machine
@pytest.mark.parametrize("name", ["ball", "bottle", "plant"])
def test_procedure_meets_its_bounds(tmp_path, name):
    scenario = load(scenarios_dir() / f"{name}.toml", overrides={"scenario.profile": "ideal"})
    bus = os.environ.get("UDROBOT_TEST_BUS")        # e.g. socketcan:vcan0 in ci/github-workflow.yml
    outcome = run_scenario(scenario, RunOptions(out_dir=tmp_path, bus=bus, progress=False))
    summary = outcome.summary
    failed = [b for b in summary["bounds"] if not b["passed"]]
    assert summary["error"] is None
    assert not failed, failed
    assert summary["verdict"] == "pass" and outcome.exit_status == 0

    # the summary is what is on disk, and its numbers come from the telemetry
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["verdict"] == "pass" and on_disk["seed"] == scenario.info.seed
    telemetry = Telemetry.load(tmp_path / "telemetry.csv")
    # the test ended 20 s after the release (end_when_done_s after the pilot's 10 s watch), before its limit
    released = telemetry.time_s[telemetry.gripper_cmd > 0.5][-1] + scenario.info.step_s
    assert len(telemetry) * scenario.info.step_s == pytest.approx(on_disk["sim_time_s"])
    assert on_disk["sim_time_s"] == pytest.approx(released + scenario.pilot.release_watch_s
                                                  + scenario.info.end_when_done_s, abs=0.05)
    assert on_disk["sim_time_s"] < scenario.info.duration_s
    error = telemetry.depth_m - telemetry.ref_depth_m
    assert on_disk["metrics"]["rmse"]["depth_m"] == pytest.approx(math.sqrt((error ** 2).mean()), rel=1e-6)
    assert set(telemetry.stage) >= {1, 2, 3, 4}                    # all four stages were played
    assert telemetry.payload_attached.max() == 1 and telemetry.payload_attached[-1] == 0   # grasped, released
    assert 1 <= on_disk["grasp_tries"] <= scenario.pilot.max_tries
    # without the pool's disturbances the pilot gets the object into the zone he flew it to (the procedures ask
    # only that it be carried elsewhere, as the paper's stage 4 did; the zone is this regression test's)
    assert on_disk["metrics"]["release_distance_m"] <= scenario.pilot.release_radius_m
    carried = next(b for b in scenario.bounds if b.metric == "carry_distance_m")    # "released elsewhere"
    assert on_disk["metrics"]["carry_distance_m"] >= carried.min
    for f in ("telemetry.csv", "bus.log", "controller.log", "report.html", "junit.xml",
              "depth.png", "attitude.png", "path.png"):             # the paper's figures; bench report DIR the rest
        assert (tmp_path / f).stat().st_size > 0, f
    # the run used a bus of its own that cannot leave the machine
    spec = BusSpec.parse(on_disk["bus"])
    if bus is None:
        assert spec.interface == "udp_multicast" and spec.channel.startswith("ff11:") and spec.options["hop_limit"] == 0


@pytest.mark.parametrize("seed", [1, 5, 6])     # the old pilot missed the bottle at all eight tries at these
def test_the_bottle_is_grasped_at_other_seeds(tmp_path, seed):
    """The grasp does not hang on the scenario's own seed: the first 260 s (approach and grasp) with a
    quick pilot (the pilot's pauses do not change his aims, which decide the tries)."""
    scenario = load(scenarios_dir() / "bottle.toml", overrides={
        "scenario.duration_s": 260.0, "pilot.retry_pause_s": 2.0, "pilot.inspect_s": 1.0,
        "scenario.profile": "ideal"})
    outcome = run_scenario(scenario, RunOptions(out_dir=tmp_path / "run", seed=seed, progress=False, report=False))
    assert outcome.summary["error"] is None and outcome.summary["seed"] == seed
    telemetry = Telemetry.load(tmp_path / "run" / "telemetry.csv")
    assert telemetry.payload_attached.max() == 1
    assert 1 <= outcome.summary["grasp_tries"] <= scenario.pilot.max_tries
