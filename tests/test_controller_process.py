"""The controller as a process on the default (machine-local) bus."""
import os
import signal
import subprocess
import sys
import time

import pytest

from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId
from bench.canbus.node import Node
from bench import params
from bench.cosim.process import die_with_parent

PLANT = params.load().values("plant")


def test_controller_imports_nothing_of_the_plant():
    code = ("import sys, bench.controller, bench.controller.app, bench.controller.__main__; "
            "print(sorted(m for m in sys.modules if m.split('.')[:2] in "
            "(['bench','fmu'],['bench','twin'],['bench','devices'],['bench','cosim']) or m == 'fmpy' or m.startswith('fmpy.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == "[]"


def test_bad_options_exit_2_with_a_clear_message():
    run = subprocess.run([sys.executable, "-m", "bench.controller", "--bus", "virtual:x", "--set", "depth.zeta=abc"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "depth.zeta: expected a finite number" in run.stderr
    run = subprocess.run([sys.executable, "-m", "bench.controller"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "no bus given" in run.stderr
    run = subprocess.run([sys.executable, "-m", "bench.controller", "--bus", "nosuchiface:0"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "unknown python-can interface" in run.stderr


def sample_messages(t_s, depth=0.8):
    usec = round(t_s * 1e6)
    return [
        codec.message(DataTypeId.PILOT_SETPOINT, timestamp={"usec": usec}, depth=1.0, roll=0.0, pitch=0.0, yaw=0.0,
                      gripper=1, armed=True),
        codec.message(DataTypeId.STATIC_PRESSURE,
                      static_pressure=PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * (depth + PLANT["sensor_z"])),
        codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": usec}, orientation_xyzw=[0, 0, 0, 1],
                      angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -PLANT["g"]]),
    ]


def collect(node, seconds):
    out, end = [], time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        transfer = node.receive(left)
        if transfer is not None:
            out.append(transfer)
    return out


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


OWNER = {DataTypeId.PILOT_SETPOINT: ids.NodeId.PILOT, DataTypeId.STATIC_PRESSURE: ids.NodeId.DEPTH,
         DataTypeId.AHRS_SOLUTION: ids.NodeId.AHRS}


def publish_as_owner(node: Node, payload, transfer_id: int) -> None:
    """Send a message as the node that owns it (the controller ignores sensors from other nodes)."""
    dtid = codec.get_dronecan_data_type(payload).default_dtid
    for frame in codec.encode(payload, source_node_id=OWNER[dtid], transfer_id=transfer_id % 32, priority=16):
        node.bus.send(frame)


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
