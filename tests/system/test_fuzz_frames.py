"""Frames from a hostile or broken bus: random bytes, unknown data types, broken multi-frame
transfers, valid framing around random payload bytes, unknown node ids.  Counted and
logged, never fatal: for the bench (reassembly, BenchPort, restbus) and for the
controller (its node and its message handlers), in-process and as a process on the bus.
"""
from __future__ import annotations

import dataclasses

import itertools
import logging
import signal
import subprocess
import sys
import time

import can
import numpy as np
import pytest
from dronecan.transport import get_dronecan_data_type
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bench import params
from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.codec import Reassembler, Transfer
from bench.canbus.ids import DataTypeId as D
from bench.canbus.node import Node
from bench.controller.app import ControllerNode
from bench.controller.config import default_config
from bench.controller.core import Controller
from bench.pilot import Setpoint
from bench.cosim.port import BenchPort
from bench.cosim.restbus import Restbus, build_nodes
from bench.scenario.loader import load
from bench.cosim.process import die_with_parent
from support.paths import ROOT

FAULTS = ROOT / "scenarios" / "faults"
OUR_NODES = {int(n) for n in ids.NodeId}
UNKNOWN_NODES = sorted(set(range(1, 128)) - OUR_NODES)
_channels = itertools.count()

frames = st.builds(
    lambda can_id, ext, data, remote, error: can.Message(
        arbitration_id=can_id if ext else can_id & 0x7FF, is_extended_id=ext, data=data,
        is_remote_frame=remote, is_error_frame=error),
    st.integers(0, 2**29 - 1), st.booleans(), st.binary(max_size=8),
    st.just(False) | st.booleans(), st.just(False) | st.booleans())


def framed(dtid: int, payload: bytes, source: int, tid: int = 0, priority: int = 16) -> list[can.Message]:
    """Valid DroneCAN framing (tail bytes, toggles, transfer CRC) around any payload bytes."""
    dtype = codec.data_type(dtid) if dtid in set(D) else None
    base_crc = dtype.base_crc if dtype is not None else 0xFFFF
    can_id = (priority << 24) | (dtid << 8) | source
    return [can.Message(arbitration_id=can_id, is_extended_id=True, data=d)
            for d in codec.frame_data(payload, base_crc, tid)]


#: Data types with a uavcan.Timestamp: a random one jumps simulated time by up to 2**56 us.
TIMESTAMPED = {D.AHRS_SOLUTION, D.PILOT_SETPOINT, D.CONTROLLER_STATUS}


def random_transfers(rng: np.random.Generator, n: int, sources=UNKNOWN_NODES + sorted(OUR_NODES)):
    """Transfers of every known data type with random payload bytes, from the given sources."""
    reassembler = Reassembler()
    out = []
    for k in range(n):
        dtid = int(rng.choice(list(D)))
        size = int(rng.integers(0, codec.data_type(dtid).get_max_bitlen() // 8 + 3))
        for frame in framed(dtid, rng.bytes(size), int(rng.choice(sources)), k & 0x1F):
            transfer = reassembler.feed(frame)
            if transfer is not None:
                out.append(transfer)
    return out, reassembler


# ---------------------------------------------------------------------- reassembly
@settings(max_examples=300, deadline=None)
@given(st.lists(frames, max_size=40))
def test_reassembler_never_raises_on_random_frames_and_counts_what_it_drops(batch):
    reassembler = Reassembler()
    delivered = sum(reassembler.feed(f) is not None for f in batch)
    # an error per frame at most, plus a stale partial
    assert delivered + sum(reassembler.errors.values()) <= 2 * len(batch)
    for f in batch:
        if not f.is_extended_id or f.is_remote_frame or f.is_error_frame:
            assert reassembler.errors["not_dronecan"] > 0


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_broken_multi_frame_transfers_are_dropped_and_counted(data):
    payload = codec.payload_bytes(codec.message(D.AHRS_SOLUTION, timestamp={"usec": 123}, orientation_xyzw=[0, 0, 0, 1],
                                                angular_velocity=[0.1, 0, 0], linear_acceleration=[0, 0, -9.81]))
    good = framed(D.AHRS_SOLUTION, payload, 40)
    broken = list(good)
    how = data.draw(st.sampled_from(["drop", "duplicate", "swap", "flip", "toggle", "truncate"]))
    i = data.draw(st.integers(0, len(good) - 1))
    if how == "drop":
        del broken[i]
    elif how == "duplicate":
        broken.insert(i, broken[i])
    elif how == "swap":
        j = data.draw(st.integers(0, len(good) - 1).filter(lambda j: j != i))
        broken[i], broken[j] = broken[j], broken[i]
    else:
        d = bytearray(broken[i].data)
        if how == "flip":
            d[data.draw(st.integers(0, len(d) - 2))] ^= 1 << data.draw(st.integers(0, 7))
        elif how == "toggle":
            d[-1] ^= 0x20
        else:
            d = d[:data.draw(st.integers(0, len(d) - 1))] + d[-1:] if len(d) > 1 else d
        broken[i] = can.Message(arbitration_id=broken[i].arbitration_id, is_extended_id=True, data=bytes(d))
    reassembler = Reassembler()
    transfers = [r for r in (reassembler.feed(f) for f in broken) if r is not None]
    assert all(t.payload.timestamp.usec == 123 for t in transfers)      # never a wrong transfer
    # the same transfer again, whole: it decodes, and the broken one has been counted by now
    again = [r for r in (reassembler.feed(f) for f in good) if r is not None]
    assert [t.payload.timestamp.usec for t in again] == [123]
    assert transfers or sum(reassembler.errors.values()) >= 1


def test_unknown_data_type_with_valid_framing_is_counted_not_raised():
    reassembler = Reassembler()
    for dtid in (4321, 19999, 65535):
        results = [reassembler.feed(f) for f in framed(dtid, bytes(range(20)), 99)]
        assert results[-1] is None
    assert reassembler.errors["unknown_type"] == 3


# ---------------------------------------------------------------------- the controller
def test_controller_handlers_survive_random_payloads_of_every_type(caplog):
    """Valid frames, random payload bytes (NaN floats, huge values, short arrays): nothing raises."""
    caplog.set_level(logging.WARNING)
    sent = []

    class Recording:
        node_id = int(ids.NodeId.CONTROLLER)

        def publish(self, payload, *, priority=0):
            sent.append(payload)

    app = ControllerNode(Recording(), Controller(default_config()))
    transfers, reassembler = random_transfers(np.random.default_rng(5), 4000, sources=sorted(OUR_NODES))
    assert len(transfers) > 1000 and reassembler.errors["decode"] > 100   # short random payloads do not decode
    for transfer in transfers:
        app.handle(transfer)
    assert sum(app.controller.rejected.values()) > 0          # unusable values are counted...
    assert any("ignored" in r.message for r in caplog.records)  # ...and logged


def test_controller_schedule_takes_a_far_future_timestamp_at_once():
    code = "from bench.canbus.clock import RateClock; p = RateClock.every(0.1); p.due(0.0); p.due(1e9)"
    try:
        subprocess.run([sys.executable, "-c", code], timeout=3, check=True)
    except subprocess.TimeoutExpired:
        pytest.fail("RateClock.due(1e9) after due(0.0) did not return within 3 s")


@settings(max_examples=200, deadline=None)
@given(st.lists(frames, max_size=30))
def test_controller_node_accepts_any_frame(batch):
    channel = f"fuzz-{next(_channels)}"
    with can.Bus(interface="virtual", channel=channel) as bus:
        node = Node(bus, ids.NodeId.CONTROLLER)
        app = ControllerNode(node, Controller(default_config()))
        for frame in batch:
            transfer = node.accept(frame)
            if transfer is not None:
                app.handle(transfer)


def test_controller_node_counts_unknown_node_ids():
    with can.Bus(interface="virtual", channel=f"fuzz-{next(_channels)}") as bus:
        node = Node(bus, ids.NodeId.CONTROLLER)
        status = codec.payload_bytes(codec.message(D.NODE_STATUS, uptime_sec=1, health=0, mode=0))
        for source in (99, 100, 126):
            [node.accept(f) for f in framed(D.NODE_STATUS, status, source)]
        assert node.errors["unknown_node"] == 2                # 100 is NodeId.BENCH


def test_controller_process_survives_a_burst_of_garbage_and_still_answers(tmp_path):
    spec = BusSpec.fresh_default()
    log = tmp_path / "controller.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen([sys.executable, "-m", "bench.controller", "--bus", str(spec)], stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=die_with_parent())
    try:
        with open_bus(spec) as bus:
            node = Node(bus, ids.NodeId.PILOT)
            deadline = time.monotonic() + 20
            while (t := node.receive(0.2)) is None or t.source_node_id != ids.NodeId.CONTROLLER:
                assert time.monotonic() < deadline and proc.poll() is None
            rng = np.random.default_rng(9)
            for _ in range(3000):                               # raw garbage
                bus.send(can.Message(arbitration_id=int(rng.integers(0, 2**29)), is_extended_id=True,
                                     data=rng.bytes(int(rng.integers(0, 9)))))
            for k in range(500):                                # random payloads of our types, unknown senders
                for frame in framed(int(rng.choice(list(D))), rng.bytes(int(rng.integers(0, 40))),
                                    int(rng.choice(UNKNOWN_NODES)), k & 0x1F):
                    bus.send(frame)
            # then proper samples (again every 0.2 s: a flood may overflow a socket buffer): it must answer
            deadline, k, answered = time.monotonic() + 15, 0, False
            while not answered:
                assert time.monotonic() < deadline and proc.poll() is None, log.read_text()[-2000:]
                usec = 1_000_000 + 10_000 * k
                k += 1
                node.publish(codec.message(D.PILOT_SETPOINT, timestamp={"usec": usec}, depth=1.0, roll=0.0,
                                           pitch=0.0, yaw=0.0, gripper=0, armed=True))
                Node(bus, ids.NodeId.DEPTH).publish(codec.message(D.STATIC_PRESSURE, static_pressure=111000.0))
                Node(bus, ids.NodeId.AHRS).publish(codec.message(
                    D.AHRS_SOLUTION, timestamp={"usec": usec}, orientation_xyzw=[0, 0, 0, 1],
                    angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -9.81]))
                until = time.monotonic() + 0.2
                while not answered and (left := until - time.monotonic()) > 0:
                    transfer = node.receive(left)
                    answered = transfer is not None and transfer.source_node_id == ids.NodeId.CONTROLLER \
                        and transfer.data_type_id == D.ESC_RAW_COMMAND
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    text = log.read_text()
    assert "dropped frame/transfer" in text and "Traceback" not in text


# ---------------------------------------------------------------------- the bench
@pytest.fixture
def restbus_on_virtual_bus():
    scenario = load(FAULTS / "bus_drop.toml")
    channel = f"fuzz-{next(_channels)}"
    bench_bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
    rogue = can.Bus(interface="virtual", channel=channel)
    nodes = build_nodes(scenario, params.load(), np.random.default_rng(1))
    port = BenchPort(bench_bus, [n.node_id for n in nodes], clock=lambda: 0.5)
    restbus = Restbus(nodes, port, {**params.load().values("plant"), **scenario.plant})
    yield port, restbus, rogue
    bench_bus.shutdown()
    rogue.shutdown()


def test_bench_port_and_restbus_survive_garbage_and_random_payloads(restbus_on_virtual_bus):
    port, restbus, rogue = restbus_on_virtual_bus
    rng = np.random.default_rng(11)
    for _ in range(3000):
        rogue.send(can.Message(arbitration_id=int(rng.integers(0, 2**29)), is_extended_id=bool(rng.random() < 0.9),
                               data=rng.bytes(int(rng.integers(0, 9)))))
    transfers, _ = random_transfers(rng, 2000, sources=UNKNOWN_NODES + [int(ids.NodeId.CONTROLLER)])
    received = 0
    while (transfer := port.receive(0.0)) is not None:
        restbus.handle(transfer, 0.5)
        received += 1
    for transfer in transfers:                                 # decoded random payloads, straight to the handlers
        restbus.handle(transfer, 0.5)
    restbus.step(0.5, 0.01)
    restbus.publish(0.5, [0.0] * 64, Setpoint(1.0, 0.0, 0.0, 0.0, False))
    errors = port.errors
    assert sum(errors.values()) > 1000
    assert errors["unknown_node"] == sum(port.unknown_sources.values()) > 0
    assert set(restbus.counters()["receive_errors"]) == set(errors)


def test_a_real_run_with_a_rogue_node_blasting_garbage_keeps_its_lockstep(tmp_path):
    """A co-simulation while another process on its bus sends garbage from unknown node ids.

    Actuator commands and sensor data are left out of the typed garbage: DroneCAN ESCs and
    grippers obey commands from any node, and so do the emulated ones; the controller takes
    sensor data from any node but its own sensors' (bench/controller/app.py SOURCES)."""
    import threading

    from bench.cosim.runner import RunOptions, run_scenario

    spec = BusSpec.fresh_default()
    stop = threading.Event()
    sent = [0]

    def rogue():
        rng = np.random.default_rng(13)
        commands = {D.ESC_RAW_COMMAND, D.HARDPOINT_COMMAND, D.ACTUATOR_ARRAY_COMMAND, D.STATIC_PRESSURE}
        untimed = sorted(set(D) - TIMESTAMPED - commands)
        with open_bus(spec) as bus:
            while not stop.is_set():
                source = int(rng.choice(UNKNOWN_NODES))
                if rng.random() < 0.5:
                    dtid = int(rng.integers(0, 2**16))
                    dtid += dtid in commands
                    frames_ = [can.Message(arbitration_id=(dtid << 8) | source,
                                           is_extended_id=True, data=rng.bytes(int(rng.integers(0, 9))))]
                else:
                    frames_ = framed(int(rng.choice(untimed)), rng.bytes(int(rng.integers(0, 30))), source,
                                     sent[0] & 0x1F)
                for frame in frames_:
                    bus.send(frame)
                sent[0] += 1
                time.sleep(0.0005)

    thread = threading.Thread(target=rogue, daemon=True)
    thread.start()
    try:
        scenario = load(FAULTS / "esc_errors.toml")
        # the flood competes for the CPU with the run in this process: give the lockstep room
        scenario = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, lockstep_timeout_s=10.0))
        outcome = run_scenario(scenario,
                               RunOptions(out_dir=tmp_path / "run", bus=str(spec), progress=False, report=False))
    finally:
        stop.set()
        thread.join()
    s = outcome.summary
    assert sent[0] > 1000
    assert s["verdict"] == "pass", s["error"]                        # as without the rogue
    assert s["counters"]["commands_received"] == 1600                # every sample answered, nothing else
    errors = s["counters"]["receive_errors"]
    assert errors.get("unknown_node", 0) > 0 and sum(errors.values()) > errors["unknown_node"]
    assert "Traceback" not in (tmp_path / "run" / "controller.log").read_text()


def test_controller_ignores_sensor_data_from_unknown_nodes():
    def commands(rogue: bool) -> list:
        sent = []

        class Recording:
            node_id = int(ids.NodeId.CONTROLLER)

            def publish(self, payload, *, priority=0):
                if get_dronecan_data_type(payload).default_dtid == D.ESC_RAW_COMMAND:
                    sent.append(list(payload.cmd))

        app = ControllerNode(Recording(), Controller(default_config()))
        for k in range(200):
            t = k * 0.01

            def msg(dtid, source, **f):
                return Transfer(int(dtid), int(source), 0, 16, codec.message(dtid, **f))

            app.handle(msg(D.PILOT_SETPOINT, ids.NodeId.PILOT, timestamp={"usec": round(t * 1e6)}, depth=1.0, roll=0.0,
                           pitch=0.0, yaw=0.0, gripper=0, armed=True))
            app.handle(msg(D.STATIC_PRESSURE, ids.NodeId.DEPTH, static_pressure=111000.0))
            if rogue and k == 100:
                app.handle(msg(D.STATIC_PRESSURE, 99, static_pressure=2e24))
            app.handle(msg(D.AHRS_SOLUTION, ids.NodeId.AHRS, timestamp={"usec": round(t * 1e6)},
                           orientation_xyzw=[0, 0, 0, 1], angular_velocity=[0, 0, 0],
                           linear_acceleration=[0, 0, -9.81]))
        return sent

    assert commands(rogue=True) == commands(rogue=False)
