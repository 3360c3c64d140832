"""The lockstep's answer rule when the kernel hands the controller's answer to the bench's socket
before the sample's own echo (a multicast datagram is not delivered to every socket of the group at
once): one RawCommand ahead of the echo is the answer if no other follows the echo; with another
after the echo, or two ahead of it, there is a node-id conflict.  The order is scripted on a
python-can virtual bus (the race cannot be provoked on demand on a real one)."""
from __future__ import annotations

import can

from bench.events import EventLog
from bench.canbus import codec, ids
from bench.canbus.node import Node
from bench.cosim.lockstep import Lockstep
from bench.cosim.port import BenchPort

D = ids.DataTypeId
CHANNEL = "lockstep-echo-order"


def _raw_command(node, value: int) -> None:
    node.publish(codec.message(D.ESC_RAW_COMMAND, cmd=[value, 0, 0, 0]), priority=ids.PRIORITY_HIGH)


class Bench:
    """A BenchPort whose bus echoes its own frames (as udp_multicast with hop_limit=0 does), with its lockstep, and a
    second bus on the channel that speaks as the controller (node 10)."""

    def __init__(self, channel: str):
        self.bus = can.Bus(interface="virtual", channel=channel, receive_own_messages=True)
        self.port = BenchPort(self.bus, [ids.NodeId.AHRS, ids.NodeId.PILOT], clock=lambda: 0.0)
        self.lockstep = Lockstep(sensor_timeout_s=0.5, timeout_s=2.0)
        self.events = EventLog()
        self.lockstep.attach(self.port, self.events)
        self.controller = Node(can.Bus(interface="virtual", channel=channel), int(ids.NodeId.CONTROLLER))
        self.delivered: list[codec.Transfer] = []
        # some traffic the bench has seen echoed, as in any run after its first step
        self.port.publish(ids.NodeId.PILOT, codec.message(D.NODE_STATUS, uptime_sec=1, health=0, mode=0),
                          ids.PRIORITY_LOW)
        assert self.port.receive(0) is None and self.port.frames_echoed == 1

    def sample(self, t: float) -> int:
        self.port.publish(ids.NodeId.AHRS, codec.message(
            D.AHRS_SOLUTION, timestamp={"usec": round(t * 1e6)}, orientation_xyzw=[0, 0, 0, 1],
            angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -9.81]), ids.PRIORITY_HIGH)
        return self.lockstep.owed()

    def wait(self, t: float) -> list[int]:
        """The lockstep wait; the first thrust value of every RawCommand it delivered."""
        self.lockstep.await_answer(self.port, lambda transfer, _t: self.delivered.append(transfer), None, t)
        return [list(x.payload.cmd)[0] for x in self.delivered if x.data_type_id == D.ESC_RAW_COMMAND]

    def close(self):
        self.controller.bus.shutdown()
        self.bus.shutdown()


def test_an_answer_ahead_of_the_echo_alone_is_the_answer():
    b = Bench(CHANNEL + "-1")
    try:
        _raw_command(b.controller, 100)          # reaches the bench's socket before ...
        assert b.sample(0.01) == 1               # ... the sample's own echo
        assert b.wait(0.01) == [100]
        assert b.lockstep.conflicts == {} and b.lockstep.ahead_of_echo == 1 and len(b.events) == 0
    finally:
        b.close()


def test_an_answer_after_the_echo_makes_the_one_ahead_of_it_a_conflict():
    b = Bench(CHANNEL + "-2")
    try:
        _raw_command(b.controller, 100)          # a rogue's (or a second one for the last sample)
        assert b.sample(0.01) == 1
        _raw_command(b.controller, 200)          # the controller's answer, after the echo
        assert b.wait(0.01) == [200]
        assert b.lockstep.conflicts == {int(ids.NodeId.CONTROLLER): 1} and b.lockstep.ahead_of_echo == 0
        assert [e.kind for e in b.events] == ["node_id_conflict"]
    finally:
        b.close()


def test_two_ahead_of_the_echo_are_a_conflict():
    b = Bench(CHANNEL + "-3")
    try:
        _raw_command(b.controller, 100)
        _raw_command(b.controller, 300)
        assert b.sample(0.01) == 1
        assert b.wait(0.01) == [100]             # the first held, the second never delivered
        assert b.lockstep.conflicts == {int(ids.NodeId.CONTROLLER): 1}
    finally:
        b.close()


def test_in_order_the_answer_is_taken_at_once():
    b = Bench(CHANNEL + "-4")
    try:
        assert b.sample(0.01) == 1
        _raw_command(b.controller, 100)
        assert b.wait(0.01) == [100]
        assert b.lockstep.conflicts == {} and b.lockstep.ahead_of_echo == 0
    finally:
        b.close()
