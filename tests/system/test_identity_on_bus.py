"""Identity on the bus, through real processes on the run's group (hop limit 0):
a rogue node sending esc.RawCommand as the controller (node 10) is a node-id conflict that fails
the run, its commands never taken as answers before a sample; two benches on one group both say so."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from bench.canbus.bus import BusSpec
from bench.cosim.process import die_with_parent
from support.processes import quiet_scenario

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux sockets")

#: A separate process that sends esc.RawCommand as node 10 (full thrust on thruster 1) every 5 ms until SIGTERM.
ROGUE = r"""
import signal, sys, time
from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.node import Node
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
with Node(open_bus(BusSpec.parse(sys.argv[1])), int(ids.NodeId.CONTROLLER)) as node:
    print("ready", flush=True)
    sent = 0
    while not stop:
        node.publish(codec.message(ids.DataTypeId.ESC_RAW_COMMAND, cmd=[8191, 0, 0, 0, 0, 0]),
                     priority=ids.PRIORITY_HIGH)
        sent += 1
        time.sleep(0.005)
print(sent, flush=True)
"""


def bench(scenario, out, spec: BusSpec) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario), "--out", str(out), "-q",
                             "--bus", str(spec)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=die_with_parent())


def finish(proc: subprocess.Popen, timeout_s: float = 240) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout_s)
    return proc.returncode, out, err


def conflict_bound(summary: dict) -> dict:
    return next(b for b in summary["bounds"] if b["name"] == "no node-id conflict on the bus")


def test_a_quiet_run_passes_its_built_in_node_id_bound(tmp_path):
    status, out, err = finish(bench(quiet_scenario(tmp_path, 2.0, timeout_s=5.0), tmp_path / "run",
                                    BusSpec.fresh_default()))
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert status == 0, err
    bound = conflict_bound(summary)
    assert bound["passed"] and bound["value"] == 0 and summary["counters"]["node_id_conflicts"] == {}
    assert "no node-id conflict on the bus" in out                 # in the bounds table


def test_a_rogue_node_10_is_a_conflict_that_fails_the_run(tmp_path):
    spec = BusSpec.fresh_default()
    rogue = subprocess.Popen([sys.executable, "-c", ROGUE, str(spec)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())
    try:
        assert rogue.stdout.readline().strip() == "ready", rogue.communicate()
        status, out, err = finish(bench(quiet_scenario(tmp_path, 3.0, timeout_s=5.0), tmp_path / "run", spec))
    finally:
        rogue.terminate()
        rogue_out, _ = rogue.communicate(timeout=30)
    sent = int(rogue_out.split()[-1])
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert status == 1 and summary["verdict"] == "fail", (summary["error"], err[-2000:])
    bound = conflict_bound(summary)
    conflicts = summary["counters"]["node_id_conflicts"]["10"]
    assert not bound["passed"] and bound["value"] == conflicts and 0 < conflicts <= sent + 300
    events = [e for e in summary["events"] if e["kind"] == "node_id_conflict"]
    assert len(events) == 1 and events[0]["detail"].startswith("node 10: an esc.RawCommand")
    assert err.count("node-id conflict at t =") == 1 and "node 10" in err
    assert summary["counters"]["commands_received"] == 300        # one answer taken per sample, no more


def test_two_benches_on_one_group_both_say_so(tmp_path):
    spec = BusSpec.fresh_default()
    scenario = quiet_scenario(tmp_path, 3.0, timeout_s=10.0)
    runs = [bench(scenario, tmp_path / name, spec) for name in ("a", "b")]
    results = [finish(proc) for proc in runs]
    for name, (status, out, err) in zip(("a", "b"), results):
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        assert status in (1, 3), err[-2000:]           # failed by the bound, or aborted by the confusion
        assert "node-id conflict at t =" in err
        conflicts = summary["counters"]["node_id_conflicts"]
        assert sum(conflicts.values()) > 0 and set(conflicts) - {"10"}    # the other bench's nodes too
        if status == 1:
            assert not conflict_bound(summary)["passed"]
