"""uavcan.protocol.GetNodeInfo: every emulated node of a running bench and its controller answer (name,
software version), asked on the run's own udp_multicast bus (a fresh ff11:: group, hop_limit=0)."""
from __future__ import annotations

import json
import subprocess
import sys
import time

import dronecan

from bench import __version__
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import BENCH_NODES, DataTypeId, NodeId, ServiceTypeId, node_name
from bench.canbus.node import Node
from bench.cosim.process import die_with_parent
from support.processes import quiet_scenario

ASKER = 127                   # not a node of ids.NodeId: neither the bench's nor the controller's id


def test_every_emulated_node_and_the_controller_of_a_running_bench_answer_get_node_info(tmp_path):
    spec = BusSpec.fresh_default()
    assert spec.options["hop_limit"] == 0 and spec.channel.startswith("ff11:")
    scenario = quiet_scenario(tmp_path, duration_s=8.0)
    with Node(open_bus(spec), ASKER) as asker:
        argv = ["run", str(scenario), "--out", str(tmp_path / "run"), "--bus", str(spec), "--realtime", "-q"]
        bench = subprocess.Popen([sys.executable, "-m", "bench.cli", *argv], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())
        try:
            deadline = time.monotonic() + 90.0           # an FMU build, the controller's start
            stepping, started = set(), {NodeId.PILOT, NodeId.CONTROLLER}
            while not started <= stepping and time.monotonic() < deadline:
                assert bench.poll() is None, bench.communicate()
                t = asker.receive(0.2)
                if t is not None and t.data_type_id == DataTypeId.NODE_STATUS and t.request is None:
                    stepping.add(t.source_node_id)       # the pilot station speaks from t = 0
            assert started <= stepping, "the bench did not start"
            nodes = [*BENCH_NODES, NodeId.CONTROLLER]
            for node in nodes:
                asker.request(node, dronecan.uavcan.protocol.GetNodeInfo.Request())
            answers = {}
            deadline = time.monotonic() + 3.0
            while len(answers) < len(nodes) and time.monotonic() < deadline:
                t = asker.receive(0.1)
                if t is not None and t.request is False and t.data_type_id == ServiceTypeId.GET_NODE_INFO \
                        and t.dest_node_id == ASKER:
                    answers[t.source_node_id] = t.payload
        finally:
            out, err = bench.communicate(timeout=120)
    major, minor = (int(x) for x in __version__.split(".")[:2])
    assert set(answers) == set(nodes)
    for node, info in answers.items():
        expected = "udrobot-controller" if node == NodeId.CONTROLLER else f"udrobot.bench.{node_name(node)}"
        assert bytes(info.name).decode() == expected
        assert (info.software_version.major, info.software_version.minor) == (major, minor)
        assert info.status.health == 0 and 0 <= info.status.uptime_sec <= 8
    assert bench.returncode == 0, out + err                  # the run went on and passed its bounds
    decoded = subprocess.run([sys.executable, "-m", "bench.cli", "decode", str(tmp_path / "run" / "bus.log"), "--json"],
                             capture_output=True, text=True, timeout=120).stdout
    logged = [json.loads(line) for line in decoded.splitlines() if '"uavcan.protocol.GetNodeInfo"' in line]
    asked = sorted(e["dest"] for e in logged if e["kind"] == "request" and e["source"] == ASKER)
    answered = sorted(e["source"] for e in logged if e["kind"] == "response" and e["dest"] == ASKER)
    assert asked == answered == sorted(nodes)                     # bus.log has the requests and the answers
