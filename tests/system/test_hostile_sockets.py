"""The default bus's socket on a hostile machine: bound to the run's group, IPv6 only,
a datagram that is not a frame counted and skipped, a large receive buffer and a count of what
the kernel dropped when it was full, frames sent as a node's own id by another node reported.

Every datagram here stays on this machine (hop limit 0, interface-local group, loopback)."""
from __future__ import annotations

import collections
import os
import socket
import struct
import sys
from pathlib import Path

import can
import pytest
from can.interfaces.udp_multicast.utils import pack_message

from bench.canbus import codec, wait
from bench.canbus.bus import (RECEIVE_BUFFER_BYTES, BusSpec, kernel_drops, multicast_hop_limit, open_bus,
                              receive_buffer_bytes)
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.node import Node
from bench.cosim.port import BenchPort

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the socket hardening is Linux's")

FRAME = can.Message(arbitration_id=0x1234 << 8 | 21, is_extended_id=True, data=b"\x01\x02\xc0")


def sender(hops: int = 0) -> socket.socket:
    """A plain IPv6 UDP socket that sends multicast with ``hops`` (0: never off the machine)."""
    sock = socket.socket(socket.AF_INET6, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, hops)
    return sock


def own_socket(bus: can.BusABC) -> socket.socket:
    return socket.socket(fileno=os.dup(bus.fileno()))


def udp6_drops(inode: int) -> int:
    """The drop counter of a socket in /proc/net/udp6 (the last column), found by inode."""
    for line in Path("/proc/net/udp6").read_text().splitlines()[1:]:
        fields = line.split()
        if int(fields[9]) == inode:
            return int(fields[-1])
    raise LookupError(inode)


@pytest.fixture
def bus():
    spec = BusSpec.fresh_default()
    with open_bus(spec) as opened:
        yield spec, opened


def test_the_socket_is_bound_to_the_group_ipv6_only_with_hop_limit_zero(bus):
    spec, opened = bus
    with own_socket(opened) as sock:
        address = sock.getsockname()
        assert address[:2] == (spec.channel, spec.options["port"])       # not [::]
        assert address[3] > 0                                             # on one interface (the multicast route's)
        assert sock.family == socket.AF_INET6
        assert sock.getsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY) == 1
        assert not sock.get_inheritable()                                 # no child process gets it
    assert multicast_hop_limit(opened) == 0


def test_only_datagrams_to_the_group_arrive(bus):
    """A frame sent to the group arrives; the same frame over IPv4 to the port, as IPv6 unicast
    to the port, or to another group on the same port does not."""
    spec, opened = bus
    port, datagram = spec.options["port"], pack_message(FRAME)
    other_group = BusSpec.fresh_default().channel
    with sender() as tx, socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as other:
        # a member of the other group, so that the kernel loops datagrams to it back at all
        other.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        other.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        other.bind(("::", port))
        other.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP,
                         socket.inet_pton(socket.AF_INET6, other_group) + struct.pack("@I", 0))
        other.settimeout(2.0)
        tx.sendto(datagram, (other_group, port))
        assert other.recv(4096) == datagram                               # it was delivered on this machine
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as v4:
            v4.sendto(datagram, ("127.0.0.1", port))
        tx.sendto(datagram, ("::1", port))
        assert opened.recv(0.3) is None                                   # none of the three reached the bus
        tx.sendto(datagram, (spec.channel, port))
        received = opened.recv(2.0)
    assert received is not None and received.arbitration_id == FRAME.arbitration_id


def test_a_datagram_that_is_not_a_frame_is_counted_and_skipped(bus):
    spec, opened = bus
    errors: collections.Counter = collections.Counter()
    with sender() as tx:
        for garbage in (b"not a can frame", b"\x92\x01", pack_message(FRAME)[:-3]):
            tx.sendto(garbage, (spec.channel, spec.options["port"]))
        tx.sendto(pack_message(FRAME), (spec.channel, spec.options["port"]))
    with pytest.raises(can.CanOperationError, match="could not unpack"):
        opened.recv(2.0)                                                  # what python-can alone does
    frame = wait.recv_counted(opened, 2.0, errors)
    assert frame is not None and frame.arbitration_id == FRAME.arbitration_id and bytes(frame.data) == FRAME.data
    assert errors == {wait.BAD_DATAGRAM: 2}
    assert wait.recv_counted(opened, 0.0, errors) is None                 # polling an empty socket


def test_a_failing_socket_is_still_a_bus_failure():
    class Broken(can.BusABC):
        def __init__(self):
            super().__init__(channel="broken")

        def _recv_internal(self, timeout):
            raise can.CanOperationError("Failed to wait for IP/UDP socket") from OSError(9, "Bad file descriptor")

        def send(self, msg, timeout=None):
            pass

    bus = Broken()
    with pytest.raises(can.CanOperationError, match="Failed to wait"):
        wait.recv_counted(bus, 0.1, collections.Counter())
    bus.shutdown()


def test_the_receive_buffer_is_large_and_reported(bus):
    _, opened = bus
    rmem_max = int(Path("/proc/sys/net/core/rmem_max").read_text())
    default = int(Path("/proc/sys/net/core/rmem_default").read_text())
    granted = receive_buffer_bytes(opened)
    assert granted >= min(RECEIVE_BUFFER_BYTES, rmem_max)                 # Linux doubles what it grants
    if rmem_max > default:
        assert granted > default * 2


def test_kernel_drops_count_what_a_full_receive_buffer_lost(bus):
    """Nobody reads the bus while a sender floods it: the kernel drops, and the bus says how many
    (SO_MEMINFO), as /proc/net/udp6 does for the same socket."""
    spec, opened = bus
    assert kernel_drops(opened) == 0
    datagram = pack_message(FRAME)
    with sender() as tx:
        for _ in range(200_000):
            tx.sendto(datagram, (spec.channel, spec.options["port"]))
            if kernel_drops(opened):
                break
        for _ in range(1000):
            tx.sendto(datagram, (spec.channel, spec.options["port"]))
    drops = kernel_drops(opened)
    assert drops >= 1000
    with own_socket(opened) as sock:
        assert udp6_drops(os.fstat(sock.fileno()).st_ino) == drops


def test_the_lockstep_can_say_the_kernel_dropped(bus):
    spec, opened = bus
    port = BenchPort(opened, [int(NodeId.AHRS)], clock=lambda: 0.0)
    assert port.overload_note() == "" and port.socket_counters()["kernel_drops"] == 0
    with sender() as tx:
        while not kernel_drops(opened):
            tx.sendto(pack_message(FRAME), (spec.channel, spec.options["port"]))
    note = port.overload_note()
    assert f"the kernel dropped {kernel_drops(opened)} datagrams" in note and "overloaded" in note
    counters = port.socket_counters()
    assert counters["kernel_drops"] > 0 and counters["receive_buffer_bytes"] == receive_buffer_bytes(opened)


def test_a_node_reports_frames_sent_with_its_id_by_another_node():
    spec = BusSpec.fresh_default()
    status = codec.message(DataTypeId.NODE_STATUS, uptime_sec=7, health=0, mode=0)
    with Node(open_bus(spec), int(NodeId.CONTROLLER)) as ours, Node(open_bus(spec), int(NodeId.CONTROLLER)) as rogue, \
            Node(open_bus(spec), int(NodeId.AHRS)) as ahrs:
        for _ in range(3):
            ours.publish(status)                       # our own frames come back: echoes, not conflicts
        rogue.publish(codec.message(DataTypeId.NODE_STATUS, uptime_sec=99, health=0, mode=0))
        ahrs.publish(status)
        transfer = ours.receive(2.0)
        assert transfer is not None and transfer.source_node_id == NodeId.AHRS
        assert ours.errors["own_id_conflict"] == 1
        transfer = rogue.receive(2.0)                   # and the rogue sees ours before the AHRS's
        assert transfer is not None and transfer.source_node_id == NodeId.AHRS
        assert rogue.errors["own_id_conflict"] == 3
