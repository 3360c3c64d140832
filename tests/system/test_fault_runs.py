"""Every declared fault in a real co-simulation (FMU, restbus, controller process on the bus):
the bench's and the controller's reaction, the verdict, the events the report shows.

One short run per fault kind (scenarios/faults/*.toml: grasp at about 7 s, fault at
10 s), each run once per session and shared by its assertions.  About a minute in all.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench import params
from bench.canbus.log import LogError, decode_log
from bench.cosim.runner import RunOptions, run_scenario
from bench.errors import EXIT_ABORTED, EXIT_FAIL, EXIT_PASS
from bench.report import write_report
from bench.telemetry.table import Telemetry
from bench.scenario.loader import load
from support.paths import ROOT

FAULTS = ROOT / "scenarios" / "faults"
PLANT = params.load().values("plant")
FAILSAFE, ACTIVE = 2, 1          # udrobot.ControllerStatus MODE_FAILSAFE, MODE_ACTIVE


class Run:
    def __init__(self, out: Path, status: int):
        self.out = out
        self.status = status
        self.summary = json.loads((out / "summary.json").read_text())
        self.tm = Telemetry.load(out / "telemetry.csv")

    @property
    def verdict(self) -> str:
        return self.summary["verdict"]

    def events(self, kind: str) -> list[tuple[float, str]]:
        return [(e["time_s"], e["detail"]) for e in self.summary["events"] if e["kind"] == kind]

    def bound(self, name: str) -> dict:
        return next(b for b in self.summary["bounds"] if b["name"] == name)

    def window(self, start_s: float, end_s: float = np.inf) -> np.ndarray:
        t = self.tm.time_s
        return (t >= start_s - 1e-9) & (t < end_s - 1e-9)

    @property
    def controller_log(self) -> str:
        return (self.out / "controller.log").read_text()


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    """name -> Run, each scenario run at most once per session."""
    cache: dict[str, Run] = {}
    root = tmp_path_factory.mktemp("fault-runs")

    def get(name: str, tag: str = "") -> Run:
        key = name + tag
        if key not in cache:
            out = root / key
            outcome = run_scenario(load(FAULTS / f"{name}.toml"), RunOptions(out_dir=out, progress=False, report=False))
            cache[key] = Run(out, outcome.exit_status)
        return cache[key]
    return get


def fault_window_events(run: Run, name: str, start_s: float, end_s: float | None = None) -> None:
    """The fault is in the record: its start (and end) event with what it was."""
    starts = run.events("fault_start")
    assert [t for t, d in starts if d.startswith(name)] == [start_s]
    if end_s is not None:
        assert [t for t, d in run.events("fault_end") if d.startswith(name)] == [end_s]


# ---------------------------------------------------------------------- bus
def test_bus_drop_is_survived_every_intact_sample_answered(runs):
    run = runs("bus_drop")
    assert run.verdict == "pass" and run.status == EXIT_PASS
    fault_window_events(run, "bus_drop (rate=0.1)", 10.0)
    c = run.summary["counters"]
    sent_after = c["frames_sent"] + c["faults"]["frames_dropped"]
    assert c["faults"]["frames_dropped"] / sent_after == pytest.approx(0.1 * 6 / 16, rel=0.2)  # 10 % in 6 of 16 s
    assert c["commands_received"] == c["samples_sent"] < 1600                        # lost samples: no answer
    assert "missing_frame" in run.controller_log                                       # counted by the controller
    assert run.events("controller_mode") == [(0.0, "ACTIVE")]


def test_bus_delay_shifts_the_samples_and_keeps_the_lockstep(runs):
    run = runs("bus_delay")
    assert run.verdict == "pass"
    fault_window_events(run, "bus_delay (delay_s=0.03)", 10.0, 13.0)
    c = run.summary["counters"]
    assert c["faults"]["transfers_delayed"] > 200 * 3            # about 218 transfers/s from the bench
    assert c["commands_received"] == 1600          # every sample answered, the delayed ones included
    # on the bus (the CAN log, stamped with the simulated time), each AHRS sample is 30 ms late
    lag = {round(t, 2): round(t - item.payload.timestamp.usec * 1e-6, 3) for t, item in decode_log(run.out / "bus.log")
           if not isinstance(item, LogError) and item.data_type_id == 1000 and item.source_node_id == 40}
    assert {lag[t] for t in lag if 9.0 <= t < 10.0} == {0.0}
    assert {lag[t] for t in lag if 10.03 <= t < 13.0} == {0.03}
    assert {lag[t] for t in lag if 13.01 <= t} == {0.0}


def test_bus_corrupt_is_caught_by_the_transfer_crc_but_single_frames_get_through(runs):
    run = runs("bus_corrupt")
    c = run.summary["counters"]
    assert c["faults"]["frames_corrupted"] > 20
    assert "crc" in run.controller_log                        # multi-frame transfers: dropped and counted
    garbage = [item.payload.static_pressure for t, item in decode_log(run.out / "bus.log")
               if t >= 10.0 and not isinstance(item, LogError) and item.data_type_id == 1028
               and not 5e4 < item.payload.static_pressure < 2e5]
    assert garbage, "a flipped bit in a single-frame StaticPressure (no transfer CRC in DroneCAN) reaches the bus"
    # the controller rejects implausible pressures (out of range, or a jump of more than 0.5 m between
    # samples unless it persists) and keeps its last good sample: the run passes
    assert "StaticPressure" in run.controller_log and "ignored" in run.controller_log
    assert run.verdict == "pass" and run.status == 0


def test_silent_esc_node_goes_offline_for_the_controller_after_3_s(runs):
    run = runs("node_silent")
    assert run.verdict == "pass"
    fault_window_events(run, "node_silent (node=esc2)", 10.0)
    health = run.events("controller_health")
    assert health[0] == (0.0, "OK")
    (t_warn, detail), = [h for h in health if h[1].endswith("WARNING")]
    assert detail == "OK -> WARNING" and 13.0 <= t_warn <= 14.05     # DroneCAN offline after 3 s, NodeStatus at 1 Hz
    assert "offline" in run.controller_log
    assert run.summary["counters"]["faults"]["frames_silenced"] > 0


# ---------------------------------------------------------------------- ESC
def test_dead_thruster_stops_and_the_attitude_bounds_fail(runs):
    run = runs("esc_dead")
    w = run.window(10.0)
    assert np.all(run.tm.rpm1[w] == 0.0) and np.any(run.tm.cmd1[w] != 0)
    assert np.any(run.tm.rpm1[run.window(9.0, 10.0)] != 0)
    assert run.verdict == "fail" and run.status == EXIT_FAIL
    assert not run.bound("pitch RMS error")["passed"] and run.bound("depth RMS error")["passed"]
    # the controller has no rpm feedback: it does not notice (its health stays OK)
    assert run.events("controller_health") == [(0.0, "OK")]


def test_stuck_thruster_holds_its_speed_whatever_it_is_told(runs):
    run = runs("esc_stuck")
    w = run.window(10.0)
    assert np.all(run.tm.rpm3[w] == 300.0) and len(set(run.tm.cmd3[w])) > 10
    assert run.verdict == "fail"
    assert not run.bound("roll RMS error")["passed"]


def test_rising_esc_error_count_makes_the_controller_warn(runs):
    run = runs("esc_errors")
    assert run.verdict == "pass"
    fault_window_events(run, "esc_errors (index=2, rate_per_s=5)", 10.0, 11.0)
    health = run.events("controller_health")
    assert [d for _, d in health] == ["OK", "OK -> WARNING"]
    assert 10.0 < health[1][0] <= 11.05                       # first error at 10.2 s, NodeStatus at 1 Hz
    assert "ESC 2 (node 22) reports errors" in run.controller_log
    # the emulated ESC keeps its error_count, so its own NodeStatus stays WARNING, and so does the controller
    assert "ESC 2 (node 22) NodeStatus health 1" in run.controller_log


# ---------------------------------------------------------------------- sensors
def test_ahrs_dropout_engages_the_failsafe_after_half_a_second_and_recovers(runs):
    run = runs("sensor_dropout")
    fault_window_events(run, "sensor_dropout (sensor=ahrs)", 10.0, 12.0)
    (t_fs, _), = [m for m in run.events("controller_mode") if m[1] == "ACTIVE -> FAILSAFE"]
    assert 10.5 <= t_fs <= 10.6
    assert (t_fs, "OK -> ERROR") in run.events("controller_health")
    tm, failsafe = run.tm, run.window(10.65, 12.0)
    assert np.all(tm.controller_mode[failsafe] == FAILSAFE)
    assert np.all(tm[f"cmd{i}"][failsafe] == 0 for i in range(1, 5))            # zero thrust
    assert np.all(np.abs(tm.rpm1[run.window(11.5, 12.0)]) < np.abs(tm.rpm1[run.window(9.0, 10.0)]).mean() / 5)
    assert np.all(tm.controller_mode[run.window(12.2)] == ACTIVE)                # back by itself
    c = run.summary["counters"]
    # one zero reply per setpoint, 10.5..11.9 s
    assert c["commands_received"] - c["samples_sent"] == 15
    # 1.5 s adrift does not break the bounds
    assert run.verdict == "pass"


def test_depth_dropout_engages_the_failsafe_too(runs):
    run = runs("sensor_dropout_depth")
    (t_fs, _), = [m for m in run.events("controller_mode") if m[1] == "ACTIVE -> FAILSAFE"]
    assert 10.5 <= t_fs <= 10.6
    assert any(d == "OK -> ERROR" for _, d in run.events("controller_health"))
    assert np.all(np.isfinite(run.tm.sensor_depth_m[run.window(10.0, 12.0)]))    # the last value stays on record
    assert run.verdict == "pass"


def test_frozen_depth_sensor_is_not_noticed_and_the_robot_climbs_off(runs):
    run = runs("sensor_freeze")
    frozen = run.tm.sensor_depth_m[run.window(10.0)]
    assert len(set(frozen)) == 1
    assert np.ptp(run.tm.depth_m[run.window(10.0)]) > 0.5          # the pilot asked for 1.2 m; it believes 1.5
    assert run.events("controller_mode") == [(0.0, "ACTIVE")]      # no detection of a frozen sensor
    assert run.verdict == "fail"


def test_depth_bias_step_moves_the_robot_by_bias_over_rho_g(runs):
    run = runs("sensor_bias")
    offset_m = 981.0 / (PLANT["rho"] * PLANT["g"])
    before, after = run.window(8.0, 10.0), run.window(14.0)
    tm = run.tm
    sensed = (tm.sensor_depth_m - tm.depth_m)
    assert np.mean(sensed[after]) - np.mean(sensed[before]) == pytest.approx(offset_m, rel=0.05)
    assert np.mean(tm.depth_m[before]) - np.mean(tm.depth_m[after]) == pytest.approx(offset_m, rel=0.15)
    assert run.verdict == "fail" and not run.bound("depth RMS error")["passed"]


# ---------------------------------------------------------------------- gripper
def test_gripper_that_fails_to_close_never_grasps(runs):
    run = runs("gripper_fail_close")
    asked = run.tm.gripper_cmd == 1
    assert asked.any() and np.all(run.tm.gripper_pos[asked] == 0.0)
    assert run.events("grasp") == [] and not run.tm.payload_attached.any()
    assert run.verdict == "fail" and run.bound("grasped at the first try")["value"] in (None, 0)


def test_gripper_opening_while_carrying_drops_the_ball(runs):
    run = runs("gripper_open")
    (t_grasp, _), = run.events("grasp")
    (t_release, _), = run.events("release")
    assert t_grasp < 10.0 < t_release < 10.5
    tm = run.tm
    assert np.all(tm.payload_attached[run.window(t_grasp + 0.1, 10.0)] == 1)
    assert np.all(tm.payload_attached[run.window(t_release + 0.01)] == 0)
    assert tm.object_z_m[-1] == pytest.approx(1.8 - 0.06 / 2)                    # back on the floor
    assert tm.gripper_cmd[-1] == 1 and tm.gripper_pos[-1] < 0.05                  # asked closed, stays open
    assert run.verdict == "fail" and not run.bound("released in the target zone")["passed"]


# ---------------------------------------------------------------------- the controller process
@pytest.mark.parametrize("name, cause", [("controller_kill", "exited with status -9 at t = 10.00 s"),
                                         ("controller_hang", "did not answer the sensor sample at t = 10.00 s")])
def test_process_fault_ends_the_run_with_an_error_and_complete_files(runs, name, cause):
    run = runs(name)
    assert run.verdict == "error" and run.status == EXIT_ABORTED
    assert cause in run.summary["error"]
    assert run.summary["sim_time_s"] == 10.0
    assert len(run.tm) == 1000 and run.tm.time_s[-1] == pytest.approx(9.99)      # every step up to the fault
    decoded = list(decode_log(run.out / "bus.log"))
    assert decoded and decoded[-1][0] == pytest.approx(10.0)                        # the log reaches the fault
    assert not [i for _, i in decoded if isinstance(i, LogError)]
    assert run.summary["counters"]["controller_exit_code"] == (-9 if name == "controller_kill" else 0)


# ---------------------------------------------------------------------- determinism and the report
def test_every_kind_of_fault_repeats_exactly_with_the_same_seed(runs):
    first, second = runs("combined"), runs("combined", "-again")
    assert (first.out / "telemetry.csv").read_bytes() == (second.out / "telemetry.csv").read_bytes()
    assert first.summary["events"] == second.summary["events"]
    assert first.summary["counters"]["faults"] == second.summary["counters"]["faults"]
    assert len(first.events("fault_start")) == 10 and first.events("release")


def test_the_report_shows_the_faults_and_the_reaction(runs):
    run = runs("sensor_dropout")
    write_report(run.out)
    html = (run.out / "report.html").read_text()
    for text in ("fault_start", "sensor_dropout (sensor=ahrs) from 10 s for 2 s", "ACTIVE -&gt; FAILSAFE",
                 "OK -&gt; ERROR", "fault_end"):
        assert text in html
