"""Identity on the bus in real time (``--realtime``), where nothing is waited for: a rogue node sending
esc.RawCommand as the controller (node 10) once the run is stepping is a node-id conflict, an event and a
failed run, as in lockstep; a quiet real-time run has none."""
from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
from support.slcan import scenario

from bench.canbus.bus import BusSpec
from bench.cosim.process import die_with_parent

pytestmark = [pytest.mark.timeout(240), pytest.mark.skipif(not sys.platform.startswith("linux"), reason="sockets")]

#: RawCommand as node 10 (full thrust on thruster 1) every 20 ms: fewer than the samples, so only the count of
#: answers owed (one per sample) can tell them from the controller's.
ROGUE = r"""
import signal, sys, time
from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.node import Node
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
with Node(open_bus(BusSpec.parse(sys.argv[1])), int(ids.NodeId.CONTROLLER)) as node:
    print("ready", flush=True)
    while not stop:
        node.publish(codec.message(ids.DataTypeId.ESC_RAW_COMMAND, cmd=[8191, 0, 0, 0]), priority=ids.PRIORITY_HIGH)
        time.sleep(0.02)
"""


def realtime_run(tmp_path, rogue: bool) -> tuple[int, dict, str]:
    spec, out = BusSpec.fresh_default(), tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario(tmp_path, 6.0)), "--out", str(out),
                             "-q", "--bus", str(spec), "--realtime"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=die_with_parent())
    other = None
    try:
        if rogue:
            telemetry, deadline = out / "telemetry.csv", time.monotonic() + 120
            while not (telemetry.exists() and telemetry.read_text().count("\n") > 100):      # stepping, past start-up
                assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
                time.sleep(0.05)
            other = subprocess.Popen([sys.executable, "-c", ROGUE, str(spec)], stdout=subprocess.PIPE, text=True,
                                     preexec_fn=die_with_parent())
            assert other.stdout.readline().strip() == "ready"
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        if other is not None:
            other.terminate()
            other.communicate(timeout=20)
    return proc.returncode, json.loads((out / "summary.json").read_text()), stdout + stderr


def test_a_rogue_node_10_in_real_time_is_a_conflict_that_fails_the_run(tmp_path):
    code, summary, text = realtime_run(tmp_path, rogue=True)
    assert code == 1 and summary["verdict"] == "fail" and summary["error"] is None, text
    assert summary["realtime"]["steps"] == 600
    conflicts = summary["counters"]["node_id_conflicts"]
    assert conflicts["10"] > 0
    events = [e for e in summary["events"] if e["kind"] == "node_id_conflict"]
    assert len(events) == 1 and events[0]["time_s"] > 1.0
    assert events[0]["detail"].startswith("node 10: an esc.RawCommand that answers no sample")
    assert text.count("node-id conflict at t =") == 1
    bound = next(b for b in summary["bounds"] if b["name"] == "no node-id conflict on the bus")
    assert not bound["passed"] and bound["value"] == conflicts["10"]
    # a RawCommand taken is one answer owed: never more than the samples
    assert summary["counters"]["commands_received"] <= summary["counters"]["samples_sent"]


def test_a_quiet_real_time_run_has_no_conflict(tmp_path):
    code, summary, text = realtime_run(tmp_path, rogue=False)
    assert code == 0 and summary["verdict"] == "pass", text
    assert summary["counters"]["node_id_conflicts"] == {}
    assert summary["counters"]["commands_received"] >= 0.95 * summary["counters"]["samples_sent"]
