"""[pilot] kind = "log": the recorded setpoints at their times, the log's stages; keys validated; a bench
run flown again from its own recording gives its references and its RMS errors."""
from __future__ import annotations

import numpy as np
import pytest

from bench import api
from bench.pilot import View
from bench.pilot.log import LogPilot
from bench.errors import BadInput
from bench.recorded import read_log
from bench.metrics import evaluate
from bench.telemetry import Telemetry
from bench.scenario.schema import ScenarioError

REFS = ("ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad", "gripper_cmd")


def view(t, holding=False):
    return View(t, 0, 0, 0, 0, 0, 0, 0, 0, 0, holding)


def recording(path):
    t = np.round(np.arange(0.0, 3.0, 0.01), 3)
    Telemetry.from_arrays(time_s=t, stage=np.where(t < 1.0, 0, np.where(t < 2.0, 1, 2)),
                          **{"try": (t >= 2.0).astype(float)},
                          ref_depth_m=np.where(t < 1.5, 0.5, 1.0), ref_roll_rad=0.01 * t, ref_pitch_rad=-0.02 * t,
                          ref_yaw_rad=np.where(t < 2.5, 0.0, 0.6), gripper_cmd=(t >= 2.2).astype(float)).save(path)
    return path


def test_setpoints_hold_from_their_recorded_time_and_the_stages_are_the_logs(tmp_path):
    log = recording(tmp_path / "telemetry.csv")
    s = api.load("ball", {"pilot.kind": "log", "pilot.log": str(log)})
    pilot = LogPilot.for_scenario(s)
    first = pilot.update(view(0.0))
    assert first.depth_m == 0.5 and pilot.stage == 0
    assert pilot.update(view(1.495)).depth_m == 0.5
    step = pilot.update(view(1.5))
    assert step.depth_m == 1.0 and step.roll_rad == pytest.approx(0.015) and pilot.stage == 1
    assert pilot.update(view(1.505)).roll_rad == pytest.approx(0.015)     # held until the next sample
    late = pilot.update(view(2.3, holding=True))
    assert late.gripper_close and pilot.stage == 2 and pilot.try_number == 1 and pilot.tries_at_capture == 1
    assert pilot.update(view(9.0)).yaw_rad == 0.6                          # the last setpoint, after the log
    assert pilot.finished_at_s == 0.0          # the ball runs on 10 s after the procedure: 0 s into this log


def test_the_procedure_ends_when_the_log_does(tmp_path):
    log = recording(tmp_path / "telemetry.csv")
    s = api.load("ball", {"pilot.kind": "log", "pilot.log": str(log), "scenario.end_when_done_s": 0.5})
    pilot = LogPilot.for_scenario(s)
    pilot.update(view(2.0))
    assert pilot.finished_at_s is None
    pilot.update(view(2.5))
    assert pilot.finished_at_s == pytest.approx(2.49)                      # 0.5 s before the last sample


def test_the_log_is_relative_to_the_scenario_and_checked(tmp_path):
    recording(tmp_path / "telemetry.csv")
    scenario = tmp_path / "replay.toml"
    scenario.write_text('[scenario]\nname = "replay"\nduration_s = 10.0\n'
                        '[object]\nname = "ball"\nmass_kg = 0.121\nvolume_m3 = 0.000112\nx_m = 0.2\ny_m = 0.1\n'
                        '[pilot]\nkind = "log"\nlog = "telemetry.csv"\n')
    s = api.load(scenario)
    assert LogPilot.for_scenario(s).times[-1] == pytest.approx(2.99)
    with pytest.raises(ScenarioError, match=r"\[pilot\]\.log: expected an existing file"):
        api.load(scenario, {"pilot.log": "none.csv"})
    with pytest.raises(ScenarioError, match=r"\[pilot\]\.log: expected the recorded run to replay"):
        api.load("ball", {"pilot.kind": "log"})
    with pytest.raises(ScenarioError, match=r"\[pilot\]\.kind: expected \"log\" \(the scenario sets \[pilot\]\.log"):
        api.load("ball", {"pilot.log": "telemetry.csv"})


def test_a_recording_without_setpoints_is_bad_input(tmp_path):
    path = tmp_path / "telemetry.csv"
    Telemetry.from_arrays(time_s=np.arange(3.0), stage=np.ones(3), ref_depth_m=np.ones(3)).save(path)
    with pytest.raises(BadInput, match=r"telemetry.csv: expected the pilot's setpoints .*missing: ref_roll_rad"):
        LogPilot.from_telemetry(api.load("ball"), Telemetry.load(path))


@pytest.mark.e2e
def test_a_run_flown_again_from_its_can_log_sends_its_setpoints_and_gives_its_rms(tmp_path, fmu_path):
    """The bench's own bus.log read back (bench.recorded), its setpoints flown again at the same seed: the
    controller gets the same PilotSetpoints (values exact, times within one step) and the run its RMS errors."""
    short = {"scenario.duration_s": 60.0, "scenario.seed": 4}
    first = api.run(api.load("ball", short), tmp_path / "first", fmu=fmu_path, report=False)
    again = api.run(api.load("ball", {**short, "pilot.kind": "log", "pilot.log": str(first.out_dir / "bus.log")}),
                    tmp_path / "again", fmu=fmu_path, report=False)
    a, b = (read_log(r.out_dir / "bus.log", carry_depths=4) for r in (first, again))
    sa, sb = a.series["setpoint"], b.series["setpoint"]
    assert len(sa) == len(sb) > 500
    assert np.max(np.abs(sa.time_s - sb.time_s)) <= 0.01 + 1e-9
    for name in ("depth_m", "roll_rad", "pitch_rad", "yaw_rad", "gripper"):
        np.testing.assert_array_equal(sa[name], sb[name], err_msg=name)
    assert np.ptp(sa["depth_m"]) > 0.5 and np.ptp(sa["roll_rad"]) > 0.01        # the references did move
    np.testing.assert_array_equal(a.telemetry.stage, b.telemetry.stage)
    for axis in ("depth_m", "roll_rad", "pitch_rad", "yaw_rad"):
        x, y = (evaluate(r.telemetry, f"rmse_{axis}", signal="sensed") for r in (a, b))
        assert y == pytest.approx(x, rel=0.05), axis
