"""The stages and grasp events found in a log agree with the bench's own stage and try columns."""
from __future__ import annotations

import numpy as np
import pytest
from support.recorded import rewrite

from bench.canbus.ids import DataTypeId as D
from bench.metrics import evaluate
from bench.recorded import read_log
from bench.recorded.stages import find_stages
from bench.telemetry import Telemetry

#: How far (s) a stage change found in a log may be from the bench's: the pilot station sends at 10 Hz.
TOLERANCE_S = 0.12


@pytest.fixture(scope="module")
def both(quick_run):
    bench = Telemetry.load(quick_run.out_dir / "telemetry.csv")
    recorded = read_log(quick_run.out_dir / "bus.log", carry_depths=2)     # QUICK holds two carry depths
    return bench, recorded


def test_stage_changes_within_the_tolerance_of_the_benchs(both):
    bench, recorded = both
    found, truth = recorded.stages, bench.stages()
    assert [s.stage for s in found] == [s.stage for s in truth] == [1, 2, 3, 4]
    for mine, theirs in zip(found, truth):
        assert abs(mine.start_s - theirs.start_s) <= TOLERANCE_S, (mine, theirs)
    assert np.mean(recorded.telemetry.stage == bench.stage) > 0.99


def test_tries_grasp_and_release(quick_run, both):
    bench, recorded = both
    assert recorded.tries == quick_run.summary["grasp_tries"] >= 1
    t = recorded.telemetry.time_s
    for event in (e for e in recorded.events if e["kind"] == "try"):    # try k from its close request on
        k = int(np.searchsorted(t, event["time_s"]))
        assert recorded.telemetry["try"][k] == bench["try"][k], event
    kinds = {e["kind"]: e["time_s"] for e in recorded.events}
    theirs = {e.kind: e.time_s for e in bench.events()}
    assert abs(kinds["grasp"] - theirs["grasp"]) <= 0.15        # the gripper's 10 Hz status reports the weight
    # released: the gripper stops reporting the weight as it opens; the bench lets go a third of the way open
    assert 0.0 <= theirs["release"] - kinds["release"] <= 0.5


def test_without_the_carry_depths_stage_4_is_the_move_to_the_release_depth(both):
    bench, recorded = both
    columns = {name: recorded.telemetry[name] for name in recorded.telemetry.names}
    stages, *_ = find_stages(columns)
    start = {s.stage: s.start_s for s in stages}
    assert abs(start[4] - {s.stage: s.start_s for s in bench.stages()}[4]) <= TOLERANCE_S


def test_a_log_without_a_close_request_is_all_stage_1():
    t = np.arange(0.0, 10.0, 0.01)
    columns = {"time_s": t, "ref_depth_m": np.minimum(t, 1.0), "gripper_cmd": np.zeros_like(t),
               "payload_attached": np.zeros_like(t)}
    stages, events, stage, tries = find_stages(columns)
    assert [(s.stage, s.start_s, s.end_s) for s in stages] == [(1, 0.0, t[-1])]
    assert events == [] and not tries.any()


def test_before_the_first_setpoint_is_the_pre_roll(classic_run, tmp_path):
    def late_pilot(items):          # the pilot station's first 3 s are not in the log
        for f in items:
            if not (f.timestamp < 3.0 and (f.arbitration_id >> 8) & 0xFFFF == D.PILOT_SETPOINT):
                yield f
    run = read_log(rewrite(classic_run.out_dir / "bus.log", tmp_path / "late.log", late_pilot))
    t, stage = run.telemetry.time_s, run.telemetry.stage
    first = run.series["setpoint"].time_s[0]
    assert 3.0 <= first < 3.2
    assert np.all(stage[t < first] == 0) and np.all(stage[t >= first] == 1)
    assert [(s.stage, s.start_s) for s in run.stages] == [(1, first)]
    assert np.isfinite(evaluate(run.telemetry, "rmse_depth_m", None, signal="sensed"))   # the pre-roll not counted
