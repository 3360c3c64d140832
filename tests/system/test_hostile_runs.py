"""Hostile processes on a run's bus, as separate processes on the run's group and port
with hop limit 0: garbage datagrams and undecodable frames do not end a run or the controller;
a flood is named as overload; the controller reports another node sending as its node id."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.canbus import ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId
from bench.canbus.node import Node
from bench.cosim.process import die_with_parent
from support.controller import collect, publish_as_owner, sample_messages
from support.processes import quiet_scenario

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux sockets")

#: A separate process that sends to [group]:port (hop limit 0) until SIGTERM, then prints what it sent.
#: garbage: 14-byte datagrams that are not python-can messages, 11-bit frames, frames of unknown types;
#: flood: bursts of 1200-byte datagrams, far more than a receive buffer holds.
HOSTILE = r"""
import signal, socket, sys, time
import can
from can.interfaces.udp_multicast.utils import pack_message  # the hostile senders use hop_limit=0 too
group, port, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
tx = socket.socket(socket.AF_INET6, socket.SOCK_DGRAM)
tx.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
garbage = [b"\x00not a frame\xff", pack_message(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"x")),
           pack_message(can.Message(arbitration_id=(54321 << 8) | 77, is_extended_id=True, data=b"\x01\xc0"))]
sent = 0
print("ready", flush=True)
while not stop:
    if mode == "garbage":
        tx.sendto(garbage[sent % 3], (group, port))
        sent += 1
        time.sleep(0.001)
    else:
        for _ in range(30000):
            tx.sendto(b"\xa5" * 1200, (group, port))
        sent += 30000
        time.sleep(0.3)
print(sent, flush=True)
"""

#: A separate process that sends ``count`` NodeStatus messages as node 10 (the controller's id).
ROGUE_CONTROLLER = r"""
import sys, time
from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.node import Node
spec, count = BusSpec.parse(sys.argv[1]), int(sys.argv[2])
with Node(open_bus(spec), int(ids.NodeId.CONTROLLER)) as node:
    for i in range(count):
        node.publish(codec.message(ids.DataTypeId.NODE_STATUS, uptime_sec=1000 + i, health=0, mode=0))
        time.sleep(0.005)
"""


def start(spec: BusSpec, mode: str) -> subprocess.Popen:
    """The HOSTILE process on the group and port of ``spec``, sending."""
    proc = subprocess.Popen([sys.executable, "-c", HOSTILE, spec.channel, str(spec.options["port"]), mode],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())
    assert proc.stdout.readline().strip() == "ready", proc.communicate()
    return proc


def stop(proc: subprocess.Popen) -> int:
    """SIGTERM a hostile process; how many datagrams it sent."""
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    return int(out.split()[-1])


def bench_run(scenario: Path, out: Path, spec: BusSpec, timeout_s: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench.cli", "run", str(scenario), "--out", str(out), "-q",
                           "--bus", str(spec)], capture_output=True, text=True, timeout=timeout_s,
                          preexec_fn=die_with_parent())


def test_a_run_with_garbage_on_its_bus_passes_and_counts_it(tmp_path):
    spec = BusSpec.fresh_default()
    hostile = start(spec, "garbage")
    try:
        run = bench_run(quiet_scenario(tmp_path, 4.0, timeout_s=5.0), tmp_path / "run", spec)
    finally:
        sent = stop(hostile)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert run.returncode == 0 and summary["verdict"] == "pass", (summary["error"], run.stderr[-2000:])
    assert summary["counters"]["commands_received"] == 400           # the controller answered every sample
    errors = summary["counters"]["receive_errors"]
    assert 0 < errors["bad_datagram"] <= sent                         # the 14-byte datagrams
    assert errors["not_dronecan"] > 0 and errors["unknown_type"] > 0  # frames that do not decode
    assert run.stderr.count("skipped a datagram that is not a CAN frame") <= 1   # logged once
    log = (tmp_path / "run" / "controller.log").read_text()
    assert log.count("skipped a datagram that is not a CAN frame") == 1
    counts = dict(re.findall(r"(\w+)=(\d+)", log.rsplit("receive errors:", 1)[1].splitlines()[0]))
    assert int(counts["bad_datagram"]) > 0 and int(counts["not_dronecan"]) > 0
    assert "bus failure" not in log and "Traceback" not in log


def test_a_flooded_run_counts_kernel_drops_and_says_so(tmp_path):
    """A flood the bench cannot read fast enough: whether the run survives it or not, summary.json
    says how many datagrams the kernel dropped, and a lockstep timeout names the overload."""
    spec = BusSpec.fresh_default()
    hostile = start(spec, "flood")
    try:
        run = bench_run(quiet_scenario(tmp_path, 8.0, timeout_s=2.0), tmp_path / "run", spec)
    finally:
        sent = stop(hostile)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    socket_counters = summary["counters"]["socket"]
    assert socket_counters["receive_buffer_bytes"] >= 2 * 212992
    if not socket_counters["kernel_drops"]:
        pytest.skip(f"the kernel dropped nothing of {sent} datagrams with a receive buffer of "
                    f"{socket_counters['receive_buffer_bytes']} bytes")
    assert 0 < socket_counters["kernel_drops"] < sent
    if "lockstep timeout" in (summary["error"] or ""):
        assert run.returncode == 3
        assert f"the kernel dropped {socket_counters['kernel_drops']} datagrams" in summary["error"]
        assert "overloaded" in summary["error"]
    else:
        assert run.returncode in (0, 1), (summary["error"], run.stderr[-2000:])
        assert summary["counters"]["receive_errors"]["bad_datagram"] > 0


def test_the_controller_reports_another_node_sending_as_node_10_and_keeps_answering(tmp_path):
    spec = BusSpec.fresh_default()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    controller = subprocess.Popen([sys.executable, "-m", "bench.controller", "--bus", str(spec), "--log-level",
                                   "WARNING"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                                  preexec_fn=die_with_parent())
    try:
        with Node(open_bus(spec), ids.NodeId.BENCH) as bench:
            deadline = time.monotonic() + 30
            while not any(x.source_node_id == ids.NodeId.CONTROLLER for x in collect(bench, 0.2)):
                assert controller.poll() is None and time.monotonic() < deadline, controller.communicate()
            rogue = subprocess.run([sys.executable, "-c", ROGUE_CONTROLLER, str(spec), "20"], capture_output=True,
                                   text=True, timeout=60, preexec_fn=die_with_parent())
            assert rogue.returncode == 0, rogue.stderr
            hostile = start(spec, "garbage")
            time.sleep(0.2)
            stop(hostile)
            answers = []
            for tid, t in enumerate((0.01, 0.02, 0.03)):
                for payload in sample_messages(t):
                    publish_as_owner(bench, payload, tid)
                answers += [x for x in collect(bench, 0.5) if x.data_type_id == DataTypeId.ESC_RAW_COMMAND]
            assert len(answers) == 3 and {x.source_node_id for x in answers} == {ids.NodeId.CONTROLLER}
    finally:
        controller.send_signal(signal.SIGTERM)
        _, log = controller.communicate(timeout=30)
    assert controller.returncode == 0, log
    assert log.count("node-id conflict: another node on the bus sends as node 10") == 1
    counts = dict(re.findall(r"(\w+)=(\d+)", log.rsplit("receive errors:", 1)[1].splitlines()[0]))
    assert int(counts["own_id_conflict"]) == 20                      # every rogue NodeStatus, nothing of its own
    assert int(counts["bad_datagram"]) > 0 and int(counts["unknown_type"]) > 0
    assert "bus failure" not in log

