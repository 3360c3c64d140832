"""The bench's port: the CAN log sees every frame once, its own at send time, whenever the echoes come back."""
from __future__ import annotations

import can

from bench.canbus import codec
from bench.canbus.ids import DataTypeId, NodeId
from bench.cosim.port import BenchPort


class Recorder(can.Listener):
    def __init__(self) -> None:
        self.frames: list[tuple[int, bytes]] = []
        self.stamps: list[float] = []

    def on_message_received(self, msg: can.Message) -> None:
        self.frames.append((msg.arbitration_id, bytes(msg.data)))
        self.stamps.append(msg.timestamp)


def _raw(*cmd: int):
    return codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=list(cmd))


def test_own_frames_are_logged_when_sent_and_their_echoes_skipped():
    log = Recorder()
    with can.Bus(interface="virtual", channel="port-echo", receive_own_messages=True) as bench_bus, \
            can.Bus(interface="virtual", channel="port-echo") as ctrl_bus:
        clock = [1.0]
        port = BenchPort(bench_bus, [NodeId.AHRS, NodeId.DEPTH], clock=lambda: clock[0], listeners=[log])
        ahrs = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 5})
        port.publish(NodeId.AHRS, ahrs, 8)
        assert log.frames == []                        # handed to the log at the next receive ...
        port.flush_log()                               # ... or when asked
        sent = list(log.frames)
        assert len(sent) == len(codec.encode(ahrs, source_node_id=NodeId.AHRS, transfer_id=0, priority=8))
        for frame in codec.encode(_raw(1, 2, 3, 4), source_node_id=NodeId.CONTROLLER, transfer_id=0, priority=8):
            ctrl_bus.send(frame)                       # the controller answers ...
        clock[0] = 1.01
        port.publish(NodeId.DEPTH, codec.message(DataTypeId.STATIC_PRESSURE, static_pressure=1e5), 8)
        got = port.receive(1.0)                        # ... and the echoes come back around it
        clock[0] = 1.02
        port.flush_log()
        assert got is not None and got.source_node_id == NodeId.CONTROLLER
        assert port.receive(0.0) is None
        assert len(log.frames) == len(sent) + 2        # each frame once: ahrs, pressure (when sent), RawCommand
        assert log.frames[:len(sent)] == sent and log.frames[-1][0] & 0x7F == NodeId.CONTROLLER
        assert (log.frames[len(sent)][0] >> 8) & 0xFFFF == DataTypeId.STATIC_PRESSURE
        assert log.stamps == [1.0] * len(sent) + [1.01, 1.01]     # simulated time when sent or read, not when logged
        assert not port.errors


def test_a_frame_with_our_node_id_that_we_did_not_send_is_a_conflict():
    log = Recorder()
    with can.Bus(interface="virtual", channel="port-conflict", receive_own_messages=True) as bench_bus, \
            can.Bus(interface="virtual", channel="port-conflict") as other:
        port = BenchPort(bench_bus, [NodeId.ESC1], clock=lambda: 0.0, listeners=[log])
        port.publish(NodeId.ESC1, codec.message(DataTypeId.NODE_STATUS, uptime_sec=1), 24)
        for frame in codec.encode(codec.message(DataTypeId.NODE_STATUS, uptime_sec=99), source_node_id=NodeId.ESC1,
                                  transfer_id=3, priority=24):
            other.send(frame)                          # a real ESC with the same node id
        assert port.receive(0.1) is None               # neither our echo nor the impostor is a transfer for us
        assert port.errors["own_id_conflict"] == 1
        port.flush_log()
        assert len(log.frames) == 2                    # ours (at send time) and the impostor's


def test_get_node_info_to_a_bench_node_is_answered_as_that_node_with_its_last_status():
    import dronecan

    from bench import __version__
    from bench.canbus.node import Node

    with can.Bus(interface="virtual", channel="port-info", receive_own_messages=True) as bench_bus, \
            Node(can.Bus(interface="virtual", channel="port-info", receive_own_messages=True), 101) as asker:
        clock = [7.25]
        port = BenchPort(bench_bus, [NodeId.ESC1, NodeId.GRIPPER, NodeId.BENCH], clock=lambda: clock[0])
        port.publish(NodeId.ESC1, codec.message(DataTypeId.NODE_STATUS, uptime_sec=7, health=1), 24)   # WARNING
        silenced = NodeId.GRIPPER
        port.tx_filters.append(lambda t, node, frames: [] if node == silenced else frames)
        for node in (NodeId.ESC1, NodeId.GRIPPER, NodeId.BENCH, NodeId.CONTROLLER):
            asker.request(node, dronecan.uavcan.protocol.GetNodeInfo.Request())
        got = port.receive(0.5)                        # the request to the controller is not the bench's
        assert got is not None and got.request and got.dest_node_id == NodeId.CONTROLLER
        assert port.receive(0.1) is None               # the other three were answered, not returned
        answers = {t.source_node_id: t for t in asker.drain()}
        assert set(answers) == {NodeId.ESC1, NodeId.BENCH}          # the silenced gripper says nothing
        esc = answers[NodeId.ESC1]
        assert esc.request is False and esc.dest_node_id == 101 and esc.transfer_id == 0
        major, minor = (int(x) for x in __version__.split(".")[:2])
        assert bytes(esc.payload.name).decode() == "udrobot.bench.esc1"
        assert (esc.payload.software_version.major, esc.payload.software_version.minor) == (major, minor)
        assert (esc.payload.status.health, esc.payload.status.uptime_sec) == (1, 7)
        assert bytes(answers[NodeId.BENCH].payload.name).decode() == "udrobot.bench"
        assert answers[NodeId.BENCH].payload.status.health == 0
        assert port.errors == {"unknown_node": 4}      # node 101 is not a node of ids.NodeId: counted, served
        assert not asker.errors                        # the asker's own requests echo back as its own
