"""The controller as a process on the default (machine-local) bus."""
import os
import signal
import subprocess
import sys
import time

import pytest

from bench.canbus import ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId
from bench.canbus.node import Node
from bench.cosim.process import die_with_parent
from support.controller import collect, publish_as_owner, sample_messages

def test_controller_imports_nothing_of_the_plant():
    code = ("import sys, bench.controller, bench.controller.app, bench.controller.__main__; "
            "print(sorted(m for m in sys.modules if m.split('.')[:2] in "
            "(['bench','fmu'],['bench','twin'],['bench','devices'],['bench','cosim']) "
            "or m == 'fmpy' or m.startswith('fmpy.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == "[]"


def test_bad_options_exit_2_with_a_clear_message():
    run = subprocess.run([sys.executable, "-m", "bench.controller", "--bus", "virtual:x", "--set", "depth.zeta=abc"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "[controller.depth].zeta: expected a number" in run.stderr
    run = subprocess.run([sys.executable, "-m", "bench.controller"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "no bus given" in run.stderr
    run = subprocess.run([sys.executable, "-m", "bench.controller", "--bus", "nosuchiface:0"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "unknown python-can interface" in run.stderr


@pytest.fixture
def controller_process():
    spec = BusSpec.fresh_default()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "bench.controller", "--bus", str(spec), "--log-level", "WARNING"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=die_with_parent())
    try:
        yield spec, proc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_one_raw_command_per_sample_last_then_sigterm_exits_0(controller_process):
    spec, proc = controller_process
    with Node(open_bus(spec), ids.NodeId.BENCH) as bench:
        # the process needs a moment to open the bus: repeat samples until it answers
        t, answered = 0.0, False
        deadline = time.monotonic() + 20
        tid = 0
        while not answered and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read()
            for payload in sample_messages(t):
                publish_as_owner(bench, payload, tid)
            tid += 1
            answered = any(x.data_type_id == DataTypeId.ESC_RAW_COMMAND for x in collect(bench, 0.3))
            t += 0.01
        assert answered, "the controller never answered"
        # one more sample: exactly one RawCommand, and it is the controller's last message
        for payload in sample_messages(t + 0.01):
            publish_as_owner(bench, payload, tid)
        got = [x for x in collect(bench, 1.0) if x.source_node_id == ids.NodeId.CONTROLLER]
        raw = [x for x in got if x.data_type_id == DataTypeId.ESC_RAW_COMMAND]
        assert len(raw) == 1 and got[-1] is raw[0]
        cmd = list(raw[0].payload.cmd)
        assert len(cmd) == 4 and all(c > 0 for c in cmd)          # 0.2 m too shallow: push down
        assert len(set(cmd)) == 1
        types = {x.data_type_id for x in got}
        assert types <= {DataTypeId.ESC_RAW_COMMAND, DataTypeId.CONTROLLER_STATUS, DataTypeId.NODE_STATUS,
                         DataTypeId.HARDPOINT_COMMAND}
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=2) == 0
