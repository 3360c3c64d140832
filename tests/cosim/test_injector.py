"""The fault injector in-process: node fault hooks, bus faults on real frames, delays, the lockstep answer
count, events.

No co-simulation here: a BenchPort on python-can's in-process ``virtual`` bus (no
socket) and a restbus of real device nodes that publishes nothing.
"""
import itertools
import signal
from types import SimpleNamespace

import can
import numpy as np
import pytest
from dronecan.transport import get_dronecan_data_type

from bench.events import EventLog
from bench.canbus import codec, ids
from bench.canbus.codec import Reassembler, Transfer
from bench.canbus.ids import DataTypeId as D
from bench.controller.app import ControllerNode
from bench.controller.config import default_config
from bench.controller.core import Controller
from bench import params
from bench.cosim.injector import EFFECTS, ControllerWatch, FaultInjector, describe
from bench.cosim.lockstep import ControllerAnswers, Lockstep
from bench.cosim.port import BenchPort
from bench.cosim.restbus import Restbus, build_nodes
from bench.devices.sensors import SensorMode
from bench.scenario.faults import FAULT_KINDS
from bench.scenario.loader import load
from support.paths import ROOT

SCENARIO = ROOT / "scenarios" / "ball.toml"

_channels = itertools.count()


def restbus() -> Restbus:
    """The real restbus nodes, healthy; ``opened`` counts the gripper's spontaneous openings."""
    robot = params.load()
    rb = Restbus(build_nodes(load(SCENARIO), robot, np.random.default_rng(0)), None, robot.values("plant"))
    rb.opened = 0
    let_go = rb.gripper.open_spontaneously

    def opened():
        rb.opened += 1
        let_go()

    rb.gripper.open_spontaneously = opened
    return rb


def esc(rb, number):
    return rb.node(ids.ESC_NODES[number - 1])


class FakeController:
    def __init__(self):
        self.signals = []

    def signal(self, sig):
        self.signals.append(sig)


@pytest.fixture
def wire():
    """(port, listener bus): the bench's port and a second node's view of the same virtual bus."""
    channel = f"faults-{next(_channels)}"
    bench_bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
    other = can.Bus(interface="virtual", channel=channel)
    clock = SimpleNamespace(t=0.0)
    port = BenchPort(bench_bus, ids.BENCH_NODES, clock=lambda: clock.t)
    port.clock_box = clock
    port.lockstep = attach_lockstep(port)
    yield port, other
    bench_bus.shutdown()
    other.shutdown()


def fault(kind, start_s, duration_s=float("inf"), **params):
    return FAULT_KINDS[kind](start_s=start_s, duration_s=duration_s, **params)


def attach_lockstep(port, sensor_timeout_s=0.5):
    lockstep = Lockstep(sensor_timeout_s, timeout_s=5.0)
    port.on_sent.append(lockstep.sent)
    return lockstep


def injector(faults, port=None, seed=1, **kw):
    port = port or SimpleNamespace(tx_filters=[], listeners=[], send_raw=lambda *frames: None)
    return FaultInjector(faults, port, restbus(), np.random.default_rng(seed), lambda: 0.0, **kw)


def received(bus):
    frames = []
    while (msg := bus.recv(0)) is not None:
        frames.append(msg)
    return frames


def ahrs_payload(t):
    return codec.message(D.AHRS_SOLUTION, timestamp={"usec": round(t * 1e6)}, orientation_xyzw=[0, 0, 0, 1],
                         angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -9.81])


def setpoint_payload(t):
    return codec.message(D.PILOT_SETPOINT, timestamp={"usec": round(t * 1e6)}, depth=1.0, roll=0.0, pitch=0.0,
                         yaw=0.0, gripper=0, armed=True)


def publish_step(port, inj, t, ahrs=True, setpoint=True):
    """One step of the restbus order: setpoint, depth, AHRS last; returns the answers owed."""
    port.clock_box.t = t
    inj.apply(t)
    if setpoint:
        port.publish(ids.NodeId.PILOT, setpoint_payload(t), ids.PRIORITY_MEDIUM)
    port.publish(ids.NodeId.DEPTH, codec.message(D.STATIC_PRESSURE, static_pressure=110000.0), ids.PRIORITY_MEDIUM)
    if ahrs:
        port.publish(ids.NodeId.AHRS, ahrs_payload(t), ids.PRIORITY_HIGH)
    return port.lockstep.owed()


# ---------------------------------------------------------------------- registry and seams
def test_every_fault_kind_has_an_effect():
    assert set(EFFECTS) == set(FAULT_KINDS.values())


def test_a_device_fault_holds_its_seam_only_while_active_and_logs_start_and_end():
    inj = injector([fault("esc_dead", 1.0, 2.0, index=2)])
    rb = inj.restbus
    seen = []
    for k in range(40):
        inj.apply(k * 0.1)
        seen.append(esc(rb, 2).forced_rpm)
    assert seen[:10] == [None] * 10 and seen[10:30] == [0.0] * 20 and seen[30:] == [None] * 10
    assert esc(rb, 1).forced_rpm is None and [esc(rb, i).forced_rpm for i in (3, 4)] == [None, None]
    kinds = [(round(e.time_s, 3), e.kind) for e in inj.events]
    assert kinds == [(1.0, "fault_start"), (3.0, "fault_end")]
    assert inj.events[0].detail == "esc_dead (index=2) from 1 s for 2 s"


def test_overlapping_faults_on_one_seam_the_latest_wins_and_the_older_comes_back():
    inj = injector([fault("esc_stuck", 1.0, 4.0, index=1, rpm=500.0), fault("esc_dead", 2.0, 1.0, index=1)])
    values = {}
    for k in range(60):
        inj.apply(k * 0.1)
        values[round(k * 0.1, 1)] = esc(inj.restbus, 1).forced_rpm
    assert values[0.5] is None and values[1.5] == 500.0 and values[2.5] == 0.0
    assert values[3.5] == 500.0 and values[5.5] is None


@pytest.mark.parametrize("kind, fields, node, hook, value", [
    ("esc_errors", {"index": 3, "rate_per_s": 7.0}, ids.NodeId.ESC3, "error_rate_per_s", 7.0),
    ("sensor_dropout", {"sensor": "ahrs"}, ids.NodeId.AHRS, "mode", SensorMode.DROPOUT),
    ("sensor_freeze", {"sensor": "depth"}, ids.NodeId.DEPTH, "mode", SensorMode.FREEZE),
    ("sensor_bias", {"sensor": "depth", "bias": 900.0}, ids.NodeId.DEPTH, "bias", 900.0),
])
def test_device_fault_hooks(kind, fields, node, hook, value):
    inj = injector([fault(kind, 1.0, 1.0, **fields)])
    target = inj.restbus.node(node)
    healthy = getattr(target, hook)
    inj.apply(0.5)
    assert getattr(target, hook) == healthy
    inj.apply(1.0)
    assert getattr(target, hook) == value
    others = [n for n in inj.restbus.nodes if n is not target and hasattr(n, hook)]
    assert all(getattr(n, hook) == healthy for n in others)          # only the node the fault names
    inj.apply(2.0)
    assert getattr(target, hook) == healthy


def test_gripper_faults():
    inj = injector([fault("gripper_fail_close", 1.0, 1.0), fault("gripper_open", 3.0)])
    rb = inj.restbus
    inj.apply(1.0)
    assert rb.gripper.fail_to_close and rb.opened == 0
    inj.apply(2.0)
    assert not rb.gripper.fail_to_close
    inj.apply(3.0)
    assert rb.opened == 1 and rb.gripper.fail_to_close     # lets go, and stays open while active
    inj.apply(4.0)
    assert rb.opened == 1


def test_process_faults_signal_the_controller_or_say_why_not():
    inj = injector([fault("controller_hang", 1.0, 1.0), fault("controller_kill", 5.0)])
    inj.controller = FakeController()
    for t in (0.0, 1.0, 1.5, 2.0, 5.0, 6.0):
        inj.apply(t)
    assert inj.controller.signals == [signal.SIGSTOP, signal.SIGCONT, signal.SIGKILL]
    alone = injector([fault("controller_kill", 1.0)])
    alone.apply(1.0)
    assert alone.events[-1].kind == "fault_skipped" and "SIGKILL" in alone.events[-1].detail


def test_describe_names_every_parameter():
    assert describe(fault("bus_delay", 2.0, 3.0, delay_s=0.05)) == "bus_delay (delay_s=0.05) from 2 s for 3 s"
    assert describe(fault("node_silent", 4.0, node="depth")) == "node_silent (node=depth) from 4 s"


# ---------------------------------------------------------------------- bus faults on frames
def test_bus_drop_rate_one_drops_everything_and_counts_it(wire):
    port, other = wire
    inj = injector([fault("bus_drop", 0.0, rate=1.0)], port)
    assert publish_step(port, inj, 0.0) == 0
    assert received(other) == [] and port.frames_sent == 0
    encoded = sum(len(codec.encode(p, source_node_id=40, transfer_id=0, priority=8))
                  for p in (setpoint_payload(0.0), codec.message(D.STATIC_PRESSURE, static_pressure=1e5),
                            ahrs_payload(0.0)))
    assert inj.counters == {"frames_dropped": encoded}


def test_bus_drop_follows_its_rate_repeats_with_the_seed_and_leaves_the_run_stream_alone(wire):
    port, other = wire

    def pattern(seed):
        rng = np.random.default_rng(seed)
        inj = FaultInjector([fault("bus_drop", 0.0, rate=0.3)], port, restbus(), rng, lambda: 0.0)
        kept = []
        for k in range(200):
            publish_step(port, inj, k * 0.01)
            kept.append(len(received(other)))
        port.tx_filters.clear()
        port.listeners.clear()
        return kept, rng.random()

    kept, after = pattern(7)
    again, after_again = pattern(7)
    other_seed, _ = pattern(8)
    frames_per_step = 1 + 1 + len(codec.encode(ahrs_payload(0.0), source_node_id=40, transfer_id=0, priority=8)) + 3
    fraction = 1 - sum(kept) / (200 * frames_per_step)
    assert 0.25 < fraction < 0.35
    assert kept == again and kept != other_seed
    assert after == after_again == np.random.default_rng(7).random()   # the run's own stream did not move


def test_bus_corrupt_flips_one_payload_bit_and_the_transfer_crc_catches_it(wire):
    port, other = wire
    inj = injector([fault("bus_corrupt", 0.0, rate=1.0)], port)
    port.clock_box.t = 0.0
    inj.apply(0.0)
    clean = codec.encode(ahrs_payload(0.0), source_node_id=int(ids.NodeId.AHRS), transfer_id=0, priority=8)
    port.publish(ids.NodeId.AHRS, ahrs_payload(0.0), ids.PRIORITY_HIGH)
    frames = received(other)
    assert len(frames) == len(clean)
    for sent, original in zip(frames, clean):
        assert sent.arbitration_id == original.arbitration_id and sent.data[-1] == original.data[-1]
        flipped = [bin(a ^ b).count("1") for a, b in zip(sent.data, original.data)]
        assert sum(flipped) == 1
    reassembler = Reassembler()
    assert [reassembler.feed(f) for f in frames] == [None] * len(frames)
    assert reassembler.errors["crc"] == 1
    assert port.lockstep.owed() == 0


def test_node_silent_mutes_one_node_only(wire):
    port, other = wire
    inj = injector([fault("node_silent", 0.0, node="depth")], port)
    assert publish_step(port, inj, 0.0) == 1
    sources = {f.arbitration_id & 0x7F for f in received(other)}
    assert sources == {int(ids.NodeId.PILOT), int(ids.NodeId.AHRS)}


def test_bus_delay_holds_transfers_in_order_and_releases_the_rest_when_it_ends(wire):
    port, other = wire
    inj = injector([fault("bus_delay", 1.0, 0.5, delay_s=0.03)], port)
    owed, timestamps = [], []
    reassembler = Reassembler()
    for k in range(200):
        t = round(k * 0.01, 2)
        owed.append(publish_step(port, inj, t, setpoint=False))
        for frame in received(other):
            transfer = reassembler.feed(frame)
            if transfer is not None and transfer.data_type_id == D.AHRS_SOLUTION:
                timestamps.append((t, transfer.payload.timestamp.usec / 1e6))
    by_step = dict(timestamps)
    assert by_step[0.99] == 0.99                     # before: no delay
    assert 1.0 not in by_step and 1.02 not in by_step
    assert by_step[1.03] == 1.0 and by_step[1.49] == 1.46   # 30 ms late, in order
    # the fault ends at 1.5 s: the three held samples go out at once, then this step's
    assert [ts for t, ts in timestamps if t == 1.5] == [1.47, 1.48, 1.49, 1.5]
    assert owed[150] == 4 and owed[103] == 1 and owed[101] == 0
    assert [ts for _, ts in timestamps] == sorted(ts for _, ts in timestamps)
    assert sum(owed) == 200 == len(timestamps)


# ---------------------------------------------------------------------- the lockstep answer count
def test_answers_follow_the_real_controller_through_outages():
    """ControllerAnswers predicts exactly the RawCommands of bench.controller.app, step by step."""
    rng = np.random.default_rng(3)
    sent = []

    class Recording:
        node_id = int(ids.NodeId.CONTROLLER)

        def publish(self, payload, *, priority=0):
            sent.append(get_dronecan_data_type(payload).default_dtid)

    app = ControllerNode(Recording(), Controller(default_config()))
    answers = ControllerAnswers(default_config().sensor_timeout_s)
    outage_until = -1
    for k in range(1500):
        t = k * 0.01
        if k > outage_until and rng.random() < 0.004:
            outage_until = k + int(rng.integers(10, 150))       # 0.1 .. 1.5 s without AHRS
        sent.clear()
        if k % 10 == 0 or rng.random() < 0.05:
            answers.arrived(D.PILOT_SETPOINT, t)
            app.handle(Transfer(int(D.PILOT_SETPOINT), int(ids.NodeId.PILOT), 0, 16, setpoint_payload(t)))
        if k > outage_until:
            answers.arrived(D.AHRS_SOLUTION, t)
            app.handle(Transfer(int(D.AHRS_SOLUTION), int(ids.NodeId.AHRS), 0, 8, ahrs_payload(t)))
        assert answers.take() == sent.count(D.ESC_RAW_COMMAND), f"step {k}"


def test_answers_ignore_other_types_and_count_one_per_instant():
    answers = ControllerAnswers(0.5)
    answers.arrived(D.NODE_STATUS, 0.0)
    answers.arrived(D.AHRS_SOLUTION, 0.0)
    answers.arrived(D.AHRS_SOLUTION, 0.0)
    assert answers.take() == 1
    answers.arrived(D.PILOT_SETPOINT, 0.3)
    answers.arrived(D.PILOT_SETPOINT, 0.6)       # 0.6 s after the last sample: failsafe reply
    answers.arrived(D.AHRS_SOLUTION, 0.6)        # same instant: no second answer
    assert answers.take() == 1


# ---------------------------------------------------------------------- reaction events
def controller_frames(dtid, **fields):
    return codec.encode(codec.message(dtid, **fields), source_node_id=int(ids.NodeId.CONTROLLER), transfer_id=1,
                        priority=16)


def test_controller_watch_notes_health_and_mode_changes_on_simulated_time():
    events, clock = EventLog(), SimpleNamespace(t=0.0)
    watch = ControllerWatch(events, clock=lambda: clock.t)
    status = {"timestamp": {"usec": 1}, "wrench": [0.0] * 4, "thrust": [0.0] * 4, "saturation": 0}
    script = [(0.0, D.NODE_STATUS, {"health": 0}), (0.5, D.CONTROLLER_STATUS, {**status, "mode": 1}),
              (1.0, D.NODE_STATUS, {"health": 0}), (2.0, D.NODE_STATUS, {"health": 1}),
              (5.5, D.CONTROLLER_STATUS, {**status, "mode": 2}), (6.0, D.NODE_STATUS, {"health": 2})]
    for t, dtid, fields in script:
        clock.t = t
        for frame in controller_frames(dtid, **fields):
            watch.on_message_received(frame)
    watch.on_message_received(can.Message(arbitration_id=(341 << 8) | 21, data=b"\x00" * 7 + b"\xc0"))  # an ESC
    assert [(e.time_s, e.kind, e.detail) for e in events] == [
        (0.0, "controller_health", "OK"), (0.5, "controller_mode", "ACTIVE"),
        (2.0, "controller_health", "OK -> WARNING"), (5.5, "controller_mode", "ACTIVE -> FAILSAFE"),
        (6.0, "controller_health", "WARNING -> ERROR")]


@pytest.mark.parametrize("fd", [True, False], ids=["fd", "classic"])
def test_a_corrupted_sample_is_owed_an_answer_exactly_when_it_still_reaches_the_controller(fd):
    """No transfer CRC protects a single frame (every message on CAN FD): the controller gets the changed
    ahrs.Solution and answers it, so the barrier must wait for that answer; on classic CAN the five-frame
    ahrs.Solution fails its CRC and is never answered."""
    channel = f"faults-{next(_channels)}"
    protocol = can.CanProtocol.CAN_FD if fd else can.CanProtocol.CAN_20
    with can.Bus(interface="virtual", channel=channel, protocol=protocol) as bench_bus, \
            can.Bus(interface="virtual", channel=channel, protocol=protocol) as ctrl_bus:
        port = BenchPort(bench_bus, ids.BENCH_NODES, clock=lambda: 1.0)
        lockstep = attach_lockstep(port)
        inj = injector([fault("bus_corrupt", 0.0, rate=1.0)], port)
        inj.apply(1.0)
        sample = codec.message(D.AHRS_SOLUTION, timestamp={"usec": 1_000_000}, orientation_xyzw=[0, 0, 0, 1])
        assert not port.publish(ids.NodeId.AHRS, sample, 8)                   # changed on its way
        reassembler = codec.Reassembler()
        got = [t for t in (reassembler.feed(f) for f in received(ctrl_bus)) if t is not None]
        assert len(got) == (1 if fd else 0)                                 # what the controller gets
        assert lockstep.owed() == len(got)
