"""The master steps the plant while the controller answers only where that changes no thrust."""
from __future__ import annotations

import csv
from pathlib import Path
from types import SimpleNamespace

import pytest

from bench import params
from bench.canbus.bus import BusSpec
from bench.cosim import master
from bench.cosim.exchange import AheadExchange, RealtimeExchange, steps_ahead
from bench.cosim.lockstep import Lockstep
from bench.devices.esc import EscModel
from bench.cosim.runner import RunOptions, run_scenario
from bench.scenario import scenarios_dir
from bench.scenario.loader import load


def rotors(dead_time_s: float) -> list[EscModel]:
    esc = {**params.load().values("esc"), "dead_time": dead_time_s}
    return [EscModel(i, esc) for i in range(4)]


@pytest.mark.parametrize("step_s, dead_time_s, ahead", [
    (0.01, 0.02, True),      # the robot's ESCs: 20 ms dead time, two steps
    (0.01, 0.01, True),      # a command acts at the next communication point
    (0.02, 0.02, True),
    (0.05, 0.02, False),     # a command acts within the step: the plant waits for it
    (0.01, 0.0, False),
])
def test_the_plant_steps_ahead_only_when_no_command_can_act_within_the_step(step_s, dead_time_s, ahead):
    assert steps_ahead(rotors(dead_time_s), step_s) is ahead


@pytest.mark.parametrize("realtime, exchange", [(False, AheadExchange), (True, RealtimeExchange)])
def test_real_time_runs_step_after_the_answer_and_wait_for_nothing(tmp_path, realtime, exchange):
    sim = master.CoSimulation(load(scenarios_dir() / "ball.toml"), tmp_path, bus=BusSpec.fresh_default(),
                              controller_argv=None, realtime=realtime, progress=False)
    restbus = SimpleNamespace(rotors=rotors(0.02), real_escs=[], handle=lambda transfer, t: None)
    rig = SimpleNamespace(restbus=restbus, controller=None, port=None, lockstep=Lockstep(0.5, 1.0))
    assert type(sim._exchange(rig)) is exchange


def _telemetry(path: Path) -> list[list[str]]:
    with open(path, newline="") as f:
        return list(csv.reader(f))


def test_stepping_ahead_gives_the_same_run_as_stepping_after_the_answer(tmp_path, monkeypatch):
    """Before the first gripper command (the only thing that acts at once), both orders give
    byte-identical telemetry: the thrust never depends on which one ran."""
    text = (scenarios_dir() / "ball.toml").read_text().replace("duration_s = 624.0", "duration_s = 6.0")
    path = tmp_path / "ball6.toml"
    path.write_text(text)
    ahead = run_scenario(load(path), RunOptions(out_dir=tmp_path / "ahead", progress=False, report=False))
    monkeypatch.setattr(master, "steps_ahead", lambda rotors, h_s: False)
    after = run_scenario(load(path), RunOptions(out_dir=tmp_path / "after", progress=False, report=False))
    assert ahead.summary["counters"]["plant_steps_while_controller_answers"] == 1
    assert after.summary["counters"]["plant_steps_while_controller_answers"] == 0
    rows = _telemetry(tmp_path / "ahead" / "telemetry.csv")
    assert len(rows) == 601
    assert {row[rows[0].index("gripper_cmd")] for row in rows[1:]} == {"0"}
    assert len({row[rows[0].index("rpm1")] for row in rows[1:]}) > 100      # the thrusters worked
    assert rows == _telemetry(tmp_path / "after" / "telemetry.csv")
    assert (tmp_path / "ahead" / "bus.log").read_bytes() == (tmp_path / "after" / "bus.log").read_bytes()
