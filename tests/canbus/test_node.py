"""Nodes: publish/receive on a real default bus, own transfers ignored, NodeStatus on simulated time."""
from __future__ import annotations

import can
import pytest

from bench.canbus import codec
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.node import Node, NodeMonitor, NodeStatusClock


class Recorder(can.Listener):
    def __init__(self) -> None:
        self.frames: list[can.Message] = []
        self.stopped = 0

    def on_message_received(self, msg: can.Message) -> None:
        self.frames.append(msg)

    def stop(self) -> None:
        self.stopped += 1


@pytest.fixture(params=[True, False], ids=["fd", "classic"])
def spec(request) -> BusSpec:
    return BusSpec.fresh_default(fd=request.param)


def raw(*cmd: int):
    return codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=list(cmd))


def test_publish_and_receive_between_nodes(spec):
    with Node(open_bus(spec), NodeId.CONTROLLER) as ctrl, Node(open_bus(spec), NodeId.ESC1) as esc:
        ctrl.publish(raw(100, -100, 0, 8191), priority=8)
        got = esc.receive(1.0)
        assert got is not None
        assert (got.data_type_id, got.source_node_id, got.priority) == (DataTypeId.ESC_RAW_COMMAND,
                                                                        NodeId.CONTROLLER, 8)
        assert list(got.payload.cmd) == [100, -100, 0, 8191]
        assert esc.receive(0.1) is None


def test_own_transfers_are_ignored_but_listeners_see_every_frame(spec):
    recorder = Recorder()
    with Node(open_bus(spec), NodeId.BENCH, listeners=[recorder]) as bench, Node(open_bus(spec), NodeId.AHRS) as ahrs:
        bench.publish(raw(1, 2, 3, 4))                                   # 1 frame
        ahrs.publish(codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 5}))  # 5 classic frames, 1 FD
        got = bench.receive(1.0)
        assert got is not None and got.source_node_id == NodeId.AHRS     # its own RawCommand was skipped
        assert bench.receive(0.1) is None
        ahrs_frames = 1 if ahrs.fd else 5
        assert [f.arbitration_id & 0x7F for f in recorder.frames] == [NodeId.BENCH] + [NodeId.AHRS] * ahrs_frames
        assert all(f.is_fd == bench.fd for f in recorder.frames)
        assert not bench.errors
    assert recorder.stopped == 1


def test_transfer_ids_count_per_data_type_mod_32(spec):
    recorder = Recorder()
    with Node(open_bus(spec), NodeId.PILOT) as pilot, Node(open_bus(spec), NodeId.BENCH, listeners=[recorder]) as bench:
        for _ in range(34):
            pilot.publish(raw(0))
        pilot.publish(codec.message(DataTypeId.NODE_STATUS))
        got = [bench.receive(1.0) for _ in range(35)]
    assert [t.transfer_id for t in got[:34]] == list(range(32)) + [0, 1]
    assert got[34].data_type_id == DataTypeId.NODE_STATUS and got[34].transfer_id == 0


def test_unknown_node_ids_are_counted_and_delivered():
    bus = can.Bus(interface="virtual", channel="node_unknown", receive_own_messages=False)
    with Node(open_bus(BusSpec.parse("virtual:node_unknown")), NodeId.BENCH) as bench:
        for f in codec.encode(raw(5), source_node_id=127, transfer_id=0, priority=8):
            bus.send(f)
        got = bench.receive(1.0)
        assert got is not None and got.source_node_id == 127
        assert bench.errors == {"unknown_node": 1}
    bus.shutdown()


def test_receive_times_out_and_bad_node_ids_are_refused(spec):
    with Node(open_bus(spec), NodeId.BENCH) as bench:
        assert bench.receive(0.05) is None
        assert bench.drain() == []
    with pytest.raises(ValueError, match="node_id must be 1..127"):
        Node(can.Bus(interface="virtual", channel="x"), 0)


def test_node_status_once_per_second_of_simulated_time(spec):
    with Node(open_bus(spec), NodeId.ESC2) as esc, Node(open_bus(spec), NodeId.BENCH) as bench:
        clock = NodeStatusClock(esc)
        ticks = [clock.tick(k * 0.01, health=1 if k > 150 else 0) for k in range(301)]  # 0 .. 3 s
        assert [k for k, published in enumerate(ticks) if published] == [0, 100, 200, 300]
        got = [bench.receive(1.0) for _ in range(4)]
        assert bench.receive(0.05) is None
    assert [t.payload.uptime_sec for t in got] == [0, 1, 2, 3]
    assert [t.payload.health for t in got] == [0, 0, 1, 1]
    assert all(t.priority == 24 and t.source_node_id == NodeId.ESC2 for t in got)


def test_node_status_after_a_gap_does_not_burst():
    sent = []

    class FakeNode:
        def publish(self, payload, priority):
            sent.append(payload.uptime_sec)

    clock = NodeStatusClock(FakeNode(), period_s=1.0)  # type: ignore[arg-type]
    due = []
    for t in (0.0, 5.5, 5.6, 6.4, 6.5):
        due.append(clock.due(t))
        assert clock.tick(t) == due[-1]                       # due() says what tick() will do
    assert sent == [0, 5, 6]
    assert due == [True, True, False, False, True]


def status(node_id: int, health: int = 0) -> codec.Transfer:
    return codec.Transfer(DataTypeId.NODE_STATUS, node_id, 0, 24, codec.message(DataTypeId.NODE_STATUS, health=health))


def test_node_monitor_offline_after_three_seconds_of_silence():
    monitor = NodeMonitor(expected=[NodeId.ESC1, NodeId.GRIPPER])
    assert monitor.handle(status(NodeId.ESC1), 0.0)
    assert not monitor.handle(codec.Transfer(DataTypeId.ESC_RAW_COMMAND, NodeId.CONTROLLER, 0, 8, raw(0)), 0.5)
    monitor.handle(status(NodeId.ESC1), 1.0)
    assert monitor.online(1.0) == {NodeId.ESC1}
    assert monitor.offline(2.9) == set()
    assert monitor.offline(3.01) == {NodeId.GRIPPER}                  # expected, never heard
    monitor.handle(status(NodeId.GRIPPER, health=2), 3.5)
    assert monitor.offline(3.5) == set() and monitor.health(NodeId.GRIPPER) == 2
    assert monitor.offline(4.01) == {NodeId.ESC1}                     # 3.01 s since its last NodeStatus
    monitor.handle(status(NodeId.ESC1), 4.5)
    assert monitor.offline(6.4) == set() and monitor.offline(6.6) == {NodeId.GRIPPER}
    assert monitor.health(NodeId.DEPTH) is None


def test_service_requests_count_per_destination_and_answers_echo_as_own(spec):
    """Node.request counts transfer ids per (service, destination); the echo of a node's own
    request or response is its own frame, not a node-id conflict (the controller once counted its
    GetNodeInfo answer as one)."""
    import dronecan

    request = dronecan.uavcan.protocol.GetNodeInfo.Request
    with Node(open_bus(spec), NodeId.BENCH) as bench, Node(open_bus(spec), NodeId.CONTROLLER) as ctrl:
        sent = [bench.request(NodeId.CONTROLLER, request()), bench.request(NodeId.CONTROLLER, request()),
                bench.request(NodeId.ESC1, request())]
        assert sent == [0, 1, 0]
        asked = [ctrl.receive(1.0) for _ in range(3)]
        assert [(t.request, t.dest_node_id, t.transfer_id) for t in asked] == [
            (True, NodeId.CONTROLLER, 0), (True, NodeId.CONTROLLER, 1), (True, NodeId.ESC1, 0)]
        response = dronecan.uavcan.protocol.GetNodeInfo.Response()
        response.name = "udrobot-controller"
        ctrl.respond(asked[1], response)
        got = bench.receive(1.0)
        assert got.request is False and got.transfer_id == 1 and bytes(got.payload.name) == b"udrobot-controller"
        assert ctrl.receive(0.2) is None               # its own answer came back and was skipped ...
        assert bench.receive(0.1) is None
        assert not ctrl.errors and not bench.errors    # ... as its own, not as a conflict
