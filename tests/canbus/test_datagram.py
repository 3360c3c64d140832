"""The default bus's datagram link: python-can's frames, its own echoes known by their bytes and never decoded."""
from __future__ import annotations

import collections
import socket

import can
import pytest
from can.interfaces.udp_multicast.utils import pack_message

from bench.canbus import codec, wait
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.datagram import link_for
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.node import Node
from bench.cosim.port import BenchPort


def _frame(arbitration_id: int, data: bytes) -> can.Message:
    return can.Message(arbitration_id=arbitration_id, data=data, is_extended_id=True, is_fd=True,
                       bitrate_switch=True)


@pytest.fixture
def two_ends():
    spec = BusSpec.fresh_default()
    with open_bus(spec) as a, open_bus(spec) as b:
        yield spec, a, b


def test_a_link_only_on_the_bench_s_own_multicast_socket(two_ends):
    spec, a, _ = two_ends
    assert link_for(a) is not None
    with can.Bus(interface="virtual", channel="link-none") as virtual:
        assert link_for(virtual) is None


def test_frames_go_out_as_python_can_packs_them_and_come_in_as_python_can_reads_them(two_ends):
    _, a, b = two_ends
    link_a, link_b = link_for(a), link_for(b)
    sent = _frame(0x0803E828, bytes(range(64)))
    assert link_a.send(sent) == pack_message(sent)
    got = link_b.recv(2.0)
    assert (got.arbitration_id, bytes(got.data), got.is_fd, got.bitrate_switch) == (0x0803E828, bytes(range(64)),
                                                                                    True, True)
    a.send(_frame(0x123, b"\x01\x02"))              # python-can's own send reaches the link too ...
    assert bytes(link_b.recv(2.0).data) == b"\x01\x02"
    link_b.send(_frame(0x456, b"\x03"))             # ... and the link's reaches python-can's recv
    while (msg := a.recv(2.0)) is not None and msg.arbitration_id != 0x456:
        pass
    assert msg is not None and bytes(msg.data) == b"\x03"
    assert link_b.recv(0.0) is not None             # b's own echoes come back to it (hop limit 0 loops them)


def test_an_echo_is_taken_by_its_bytes_and_skipped_the_others_still_decoded(two_ends):
    _, a, b = two_ends
    link_a = link_for(a)
    own = link_a.send(_frame(0x1801550A, b"\x00" * 8))
    skipped = []

    def skip(datagram: bytes) -> bool:
        skipped.append(datagram)
        return datagram == own

    b.send(_frame(0x0804060A, b"\x07" * 4))
    got = link_a.recv(2.0, skip)
    assert got is not None and got.arbitration_id == 0x0804060A    # not the echo: decoded
    assert own in skipped and link_a.recv(0.1, skip) is None


def test_a_datagram_that_is_no_frame_is_counted_and_the_link_goes_on(two_ends):
    spec, a, b = two_ends
    link_a = link_for(a)
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as rogue:
        rogue.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
        rogue.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_IF, link_a.sock.getsockname()[3])
        rogue.sendto(b"\xc1 not msgpack", (spec.channel, spec.options["port"]))
    b.send(_frame(0x77, b"\x09"))
    errors = collections.Counter()
    msg = wait.recv_counted(a, 2.0, errors, link=link_a)
    assert errors[wait.BAD_DATAGRAM] == 1 and msg is not None and msg.arbitration_id == 0x77


def test_the_port_and_a_node_never_decode_their_own_echoes_and_still_see_each_other(two_ends):
    _, a, b = two_ends
    port = BenchPort(a, [NodeId.AHRS], clock=lambda: 0.0)
    node = Node(b, NodeId.CONTROLLER)
    port.publish(NodeId.AHRS, codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 10}), 8)
    got = node.receive(2.0)
    assert got is not None and got.source_node_id == NodeId.AHRS
    node.publish(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[1, 2, 3, 4]), priority=8)
    answer = port.receive(2.0)
    assert answer is not None and answer.source_node_id == NodeId.CONTROLLER
    assert list(answer.payload.cmd) == [1, 2, 3, 4]
    assert port.echoed_through() == port.frames_sent == 1            # its echo came back: the bus position read
    assert node.receive(0.2) is None                                  # the node's own echo: skipped
    assert node.identity.echoed == 1 and not node.errors["own_id_conflict"] and not port.errors["own_id_conflict"]


def test_a_frame_with_the_port_s_node_id_that_it_did_not_send_is_still_a_conflict(two_ends):
    _, a, b = two_ends
    port = BenchPort(a, [NodeId.ESC1], clock=lambda: 0.0)
    seen = []
    port.on_conflict.append(lambda node_id, what: seen.append(node_id))
    port.publish(NodeId.ESC1, codec.message(DataTypeId.NODE_STATUS, uptime_sec=1), 24)
    for frame in codec.encode(codec.message(DataTypeId.NODE_STATUS, uptime_sec=99), source_node_id=NodeId.ESC1,
                              transfer_id=3, priority=24, fd=True):
        b.send(frame)                                                 # another node claims node 21
    assert port.receive(0.5) is None
    assert seen == [NodeId.ESC1] and port.errors["own_id_conflict"] == 1 and port.frames_echoed == 1
