"""The bench through a USB-serial CAN adapter, end to end: ``--bus slcan:/dev/pts/N,bitrate=1000000`` on the SLCAN
stand-in, with the controller and the ESC stand-ins as separate processes behind it on a classic virtual bus.
Real ESCs in real time, ``bench esc-check``, the adapter unplugged mid-run, and the identity rules on a bus that
echoes nothing (the lockstep's answer rule, rogue and conflicting nodes, garbage frames)."""
from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
import time

import can
import numpy as np
import pytest
from support.slcan import SerialRig, bench_run, scenario

from bench.cosim.process import die_with_parent
from bench.telemetry.table import Telemetry

pytestmark = [pytest.mark.timeout(300), pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ptys")]

STANDIN_K = 300.0            # the ESC stand-in's temperature (the emulated ESCs report 293.15 K)
#: [run] keys for a loaded 2-core machine: the real-time watch judges silence on the wall clock of reading.
PATIENT = {"esc_timeout_s": 2.0, "lockstep_timeout_s": 5.0}

#: A separate process on the virtual bus sending as node ``argv[2]`` (RawCommand from 10, else NodeStatus) every 5 ms.
ROGUE = r"""
import signal, sys, time
from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.node import Node
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
node_id = int(sys.argv[2])
with Node(open_bus(BusSpec.parse(sys.argv[1])), node_id) as node:
    print("ready", flush=True)
    while not stop:
        if node_id == ids.NodeId.CONTROLLER:
            node.publish(codec.message(ids.DataTypeId.ESC_RAW_COMMAND, cmd=[8191, 0, 0, 0]), priority=ids.PRIORITY_HIGH)
        else:
            node.publish(codec.message(ids.DataTypeId.NODE_STATUS, uptime_sec=7, health=0, mode=0))
        time.sleep(0.005)
"""


def rogue(rig: SerialRig, node_id: int) -> subprocess.Popen:
    proc = rig.start("-c", ROGUE, str(rig.virtual), str(node_id), stdout=subprocess.PIPE)
    assert proc.stdout.readline().strip() == "ready"
    return proc


def test_real_escs_through_the_adapter_drive_the_plant_in_real_time(tmp_path):
    out = tmp_path / "run"
    with SerialRig(tmp_path) as rig:
        rig.controller()
        rig.escs()
        code, summary, text = bench_run(scenario(tmp_path, 5.0, **PATIENT), out, rig.slcan,
                                        "--real-esc", "--controller", "none")
    assert summary["error"] is None and code in (0, 1), text
    tel = Telemetry.load(out / "telemetry.csv")
    assert len(tel["time_s"]) == 500 and summary["realtime"]["steps"] == 500       # paced, every step
    heard = tel["esc1_temperature_K"] == STANDIN_K
    assert heard.mean() > 0.8                                                    # the stand-in's esc.Status
    for i in range(1, 5):
        rpm = tel[f"rpm{i}"]
        assert 50 < np.abs(rpm).max() <= 3000 and np.all(rpm == np.round(rpm))   # as esc.Status reports them
    counters = summary["counters"]
    # the controller's answers came through all along (a loaded machine reads fewer than it sent: they wait)
    assert counters["node_id_conflicts"] == {} and counters["commands_received"] > 100
    assert counters["socket"] == {"receive_buffer_bytes": None, "kernel_drops": None}   # a serial port: no socket
    load = counters["bus_load"]
    assert load["bitrate"] == 1_000_000 and load["real_bus"] and not load["fd"] and "bus load:" in text
    stats = rig.stats()
    assert stats["bitrate"] == 1_000_000                                          # python-can's S8
    assert stats["to_bus"] + stats["dropped_tx_full"] == counters["frames_sent"]  # every frame accounted for
    assert stats["from_bus"] >= counters["frames_received"] > 0


def test_esc_check_through_the_adapter(tmp_path):
    with SerialRig(tmp_path) as rig:
        rig.escs("--thrusters", "2", "--dead-band", "0.05", "--lag-s", "0.1", "--status-hz", "50")
        time.sleep(1.0)
        result = subprocess.run([sys.executable, "-m", "bench.cli", "esc-check", "--bus", rig.slcan, "--thrusters",
                                 "2", "--confirm"], capture_output=True, text=True, timeout=120,
                                preexec_fn=die_with_parent())
    assert result.returncode == 0, result.stdout + result.stderr
    levels = {float(m[0]): float(m[2]) for m in
              re.findall(r"^\s+([+-]\d\.\d\d)\s+(-?\d+)\s+(-?\d+)\s", result.stdout, re.M)}
    assert set(levels) == {0.3, 0.5, -0.3, 0.0}
    assert levels[0.5] == pytest.approx(3000 * (0.5 - 0.05) / 0.95, rel=0.05) and levels[-0.3] < 0


def test_the_adapter_unplugged_mid_run_ends_it_with_exit_3_and_whole_files(tmp_path):
    out = tmp_path / "run"
    with SerialRig(tmp_path) as rig:
        rig.controller()
        rig.escs()
        proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario(tmp_path, 30.0, **PATIENT)),
                                 "--out", str(out), "-q", "--bus", rig.slcan, "--real-esc", "--controller", "none"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())
        telemetry, deadline = out / "telemetry.csv", time.monotonic() + 120
        while not (telemetry.exists() and telemetry.read_text().count("\n") > 150):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.1)
        rig.unplug()
        stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 3, stdout + stderr
    summary = json.loads((out / "summary.json").read_text())
    assert re.match(r"the bus failed at t = \d+\.\d\d s: Could not (read from|write to) serial", summary["error"])
    assert "is the CAN adapter still plugged in" in summary["error"] and "the bus failed" in stdout + stderr
    assert not (out / "bench-error.txt").exists()                      # not an internal error of the bench
    with open(telemetry, newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) > 150 and all(len(row) == len(rows[0]) for row in rows)   # whole rows only
    assert 1.0 < float(rows[-1][0]) < 30.0
    frames = list(can.LogReader(out / "bus.log"))
    assert len(frames) > 1000 and frames[-1].timestamp <= float(rows[-1][0]) + 0.011


def test_a_rogue_node_10_behind_the_adapter_fails_a_lockstep_run(tmp_path):
    """No echo on a serial adapter: every RawCommand after the sample is after it, and a surplus one is a
    conflict (read before the next sample goes out), never the next sample's answer.  The rogue starts
    once the run is stepping, after the start-up handshake (which screens RawCommands on its own)."""
    out = tmp_path / "run"
    with SerialRig(tmp_path) as rig:
        rig.controller()
        proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario(tmp_path, 6.0)), "--out",
                                 str(out), "-q", "--bus", rig.slcan, "--controller", "none"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())
        telemetry, deadline = out / "telemetry.csv", time.monotonic() + 120
        while not (telemetry.exists() and telemetry.read_text().count("\n") > 50):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        rogue(rig, 10)
        stdout, stderr = proc.communicate(timeout=240)
    summary = json.loads((out / "summary.json").read_text())
    assert proc.returncode == 1 and summary["verdict"] == "fail", stdout + stderr
    counters = summary["counters"]
    assert counters["node_id_conflicts"]["10"] > 0 and counters["answers_ahead_of_echo"] == 0
    assert counters["commands_received"] == counters["samples_sent"] == 600     # one answer per sample, no more
    events = [e for e in summary["events"] if e["kind"] == "node_id_conflict"]
    assert len(events) == 1 and events[0]["detail"].startswith("node 10: an esc.RawCommand") and events[0]["time_s"] > 0
    bound = next(b for b in summary["bounds"] if b["name"] == "no node-id conflict on the bus")
    assert not bound["passed"]


def test_garbage_and_a_node_claiming_a_bench_id_behind_the_adapter(tmp_path):
    """Frames that do not decode are counted and the run goes on; a node sending as the AHRS (node 40) is a
    conflict on a bus that echoes nothing, as on one that does; without either the run passes."""
    out = tmp_path / "run"
    with SerialRig(tmp_path) as rig:
        rig.controller()
        garbage = rig.start("-c", GARBAGE, str(rig.virtual), stdout=subprocess.PIPE)
        assert garbage.stdout.readline().strip() == "ready"
        rogue(rig, 40)
        code, summary, text = bench_run(scenario(tmp_path, 3.0), out, rig.slcan, "--controller", "none")
    assert code == 1 and summary["error"] is None, text
    counters = summary["counters"]
    assert counters["node_id_conflicts"].get("40", 0) > 0 and "10" not in counters["node_id_conflicts"]
    assert counters["receive_errors"]["own_id_conflict"] > 0
    assert sum(n for kind, n in counters["receive_errors"].items() if kind != "own_id_conflict") > 0   # the garbage
    assert counters["commands_received"] == counters["samples_sent"] == 300


def test_a_quiet_lockstep_run_through_the_adapter_passes(tmp_path):
    out = tmp_path / "run"
    with SerialRig(tmp_path) as rig:
        rig.controller()
        code, summary, text = bench_run(scenario(tmp_path, 3.0), out, rig.slcan, "--controller", "none")
    assert code == 0 and summary["verdict"] == "pass", text
    assert summary["counters"]["node_id_conflicts"] == {} and summary["counters"]["commands_received"] == 300


#: Frames on the virtual bus that a CAN controller passes on but that are no DroneCAN transfer the bench knows.
GARBAGE = r"""
import signal, sys, time
import can
from bench.canbus.bus import BusSpec, open_bus
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
frames = [can.Message(arbitration_id=0x123, is_extended_id=False, data=b"x"),
          can.Message(arbitration_id=(54321 << 8) | 77, is_extended_id=True, data=b"\x01\xc0"),
          can.Message(arbitration_id=(1000 << 8) | 77, is_extended_id=True, data=b"\x01\x02\x03\x80")]
with open_bus(BusSpec.parse(sys.argv[1])) as bus:
    print("ready", flush=True)
    k = 0
    while not stop:
        bus.send(frames[k % 3])
        k += 1
        time.sleep(0.003)
"""


@pytest.mark.socketcan
@pytest.mark.skipif(not os.path.exists("/sys/class/net/vcan0"), reason="no vcan0 on this machine")
def test_socketcan_without_echoes_keeps_the_answer_rule(tmp_path):
    """SocketCAN without receive_own_messages echoes nothing, as a serial adapter: a quiet run passes, with
    one answer per sample."""
    code, summary, text = bench_run(scenario(tmp_path, 3.0), tmp_path / "run",
                                    "socketcan:vcan0,receive_own_messages=false")
    assert code == 0 and summary["verdict"] == "pass", text
    assert summary["counters"]["node_id_conflicts"] == {} and summary["counters"]["commands_received"] == 300
