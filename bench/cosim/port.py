"""The bench's connection to the bus: it speaks for all the emulated nodes at once.

One python-can bus carries the frames of every restbus node (ESCs, gripper,
sensors, pilot station), each with its own node id and transfer-id counters.
The listeners (the CAN log) see every frame of the bus once, in the order the
bench sent or read them, each stamped with the simulated time (``clock()``) of
that moment: the bench's own frames as it sent them, so the log never depends
on when the kernel hands their echoes back.  Frames reach the listeners at the
next :meth:`receive` call (or :meth:`flush_log`), i.e. while the bench waits for
the controller: logging costs nothing between a sample and its answer.

Echoes are recognised as the frames sent, in order (``frames_echoed`` counts the
frames sent whose echo came back, or was passed by a later one; transfer ids and
this check are :class:`bench.canbus.identity.NodeIdentity`, shared with
:class:`bench.canbus.node.Node`); a frame with one of the bench's node ids that it
did not send (a node-id conflict on a real bus, another bench on the group) is
logged, counted in ``errors["own_id_conflict"]``, reported to the ``on_conflict``
callbacks ``f(node_id, what)`` and ignored.  Transfers from other nodes come out of
:meth:`BenchPort.receive`.  On the default bus each frame goes out as a datagram the port
keeps, and its echo is known by those bytes, never decoded (:mod:`bench.canbus.datagram`);
anything else with one of the bench's node ids is checked as above.

A uavcan.protocol.GetNodeInfo request addressed to one of the bench's node ids is
answered here, for the node it asks (:meth:`BenchPort.receive` does not return it):
the name :func:`bench.devices.base.info_name` (``udrobot.bench.esc1``), the bench's
software version, and the status of that node's last NodeStatus (uptime: now); the
answer goes through the ``tx_filters`` as that node's own traffic (a silenced node does
not answer).  Other service requests to the bench are not for any of its nodes: dropped.

Outgoing frames pass through ``tx_filters`` (bus faults: drop, delay,
corrupt, silence), each ``f(t, node_id, frames) -> frames``; every transfer that
goes out (its frames, the simulated time it is stamped with, and whether it is
as encoded) is reported to the ``on_sent`` callbacks (the lockstep's answer book).
"""
from __future__ import annotations

import logging
import time
from typing import Callable, Iterable, Sequence

import can

from ..canbus import ids, wait
from ..canbus.bus import carries_fd, kernel_drops, receive_buffer_bytes
from ..canbus.codec import Reassembler, Transfer, encode, get_dronecan_data_type
from ..canbus.datagram import link_for
from ..canbus.identity import NodeIdentity
from ..canbus.node import node_info, service_frames
from ..devices.base import info_name

log = logging.getLogger(__name__)
_KNOWN_NODES = frozenset(int(n) for n in ids.NodeId)
_NODE_STATUS = int(ids.DataTypeId.NODE_STATUS)

TxFilter = Callable[[float, int, list], list]
OnSent = Callable[[list, float, bool], None]
OnConflict = Callable[[int, str], None]


class BenchPort:
    """Publish as any bench node, receive what the others say."""

    def __init__(self, bus: can.BusABC, own_node_ids: Iterable[int], clock: Callable[[], float],
                 listeners: Sequence[can.Listener] = ()):
        self.bus = bus
        self.identity = NodeIdentity(own_node_ids)
        self.own = self.identity.own
        self.clock = clock
        self.listeners = list(listeners)
        self.tx_filters: list[TxFilter] = []
        self.on_sent: list[OnSent] = []
        self.on_conflict: list[OnConflict] = []
        self.reassembler = Reassembler()
        self.frames_sent = 0
        self.frames_received = 0
        self.unknown_sources: dict[int, int] = {}
        self.fd = carries_fd(bus)
        self._echoes = self.identity.echoes
        self._datagrams = self.identity.datagrams
        self._link = link_for(bus)                  # the default bus: echoes known by their bytes, never decoded
        self._unlogged: list[can.Message] = []      # stamped with simulated time, not yet logged
        self._node_status: dict[int, object] = {}   # node id -> the last NodeStatus it published

    @property
    def errors(self):
        return self.reassembler.errors

    @property
    def frames_echoed(self) -> int:
        """Frames sent whose echo came back, or was passed by a later echo."""
        return self.identity.echoed

    def publish(self, node_id: int, payload, priority: int) -> bool:
        """Send one message as ``node_id``; True if all its frames went out untouched by a fault."""
        dtid = get_dronecan_data_type(payload).default_dtid
        tid = self.identity.next_transfer_id(node_id, dtid)
        if dtid == _NODE_STATUS:
            self._node_status[node_id] = payload
        return self._send(node_id, encode(payload, source_node_id=node_id, transfer_id=tid, priority=priority,
                                          fd=self.fd))

    def request(self, node_id: int, dest_node_id: int, payload, priority: int) -> int:
        """Send a service request (a dronecan ``...Request()``) as ``node_id`` to ``dest_node_id``, as it is
        (no tx filter: the start-up handshake); returns its transfer id (per service and destination)."""
        tid = self.identity.next_transfer_id(node_id, get_dronecan_data_type(payload).default_dtid, int(dest_node_id))
        self.send_raw(service_frames(payload, source_node_id=node_id, dest_node_id=int(dest_node_id), transfer_id=tid,
                                     priority=priority, request=True, fd=self.fd))
        return tid

    def _send(self, node_id: int, frames: list[can.Message]) -> bool:
        """Send one transfer of ``node_id`` through the tx filters; True if it went out untouched."""
        if not self.tx_filters:
            self.send_raw(frames)
            return True
        sent, t = frames, self.clock()
        for f in self.tx_filters:
            sent = f(t, node_id, sent)
        intact = len(sent) == len(frames) and all(a is b for a, b in zip(sent, frames))
        self.send_raw(sent, t, intact)
        return intact

    def send_raw(self, frames: list[can.Message], sent_s: float | None = None, intact: bool = True) -> None:
        """Send the frames of one transfer as they are (also those a filter held back: delay fault,
        ``sent_s`` the simulated time they are stamped with, default now); logged later."""
        if not frames:
            return
        bus, link, echoes, datagrams = self.bus, self._link, self._echoes, self._datagrams
        unlogged, now = self._unlogged, self.clock()
        for frame in frames:
            if link is None:
                bus.send(frame)
                datagrams.append(None)
            else:
                datagrams.append(link.send(frame))
            echoes.append((frame.arbitration_id, bytes(frame.data)))     # identity.sent(frame, datagram), inlined
            frame.timestamp = now
            unlogged.append(frame)
        self.frames_sent += len(frames)
        for callback in self.on_sent:
            callback(frames, now if sent_s is None else sent_s, intact)

    def flush_log(self) -> None:
        """Hand the frames sent or read since the last call to the listeners, in bus order."""
        if self._unlogged:
            frames, self._unlogged = self._unlogged, []
            for frame in frames:
                for listener in self.listeners:
                    listener.on_message_received(frame)

    def _log(self, frame: can.Message) -> None:
        frame.timestamp = self.clock()
        self._unlogged.append(frame)

    def receive(self, timeout: float | None) -> Transfer | None:
        """The next complete transfer from a node that is not the bench (None on timeout).

        ``timeout=0`` polls: it returns None as soon as the socket is empty.
        """
        self.flush_log()
        bus, feed, own, errors, is_echo = self.bus, self.reassembler.feed, self.own, self.errors, self.identity.is_echo
        link, skip = self._link, self._skip_echo
        deadline = None if not timeout else time.monotonic() + timeout
        remaining = timeout
        while True:
            msg = wait.recv_counted(bus, remaining, errors, link=link, skip=skip)
            if msg is None:
                return None
            if deadline is not None:        # steady traffic that is not a transfer must not outlast the timeout
                remaining = max(0.0, deadline - time.monotonic())
            self.frames_received += 1
            if msg.is_extended_id and (msg.arbitration_id & 0x7F) in own:     # identity.claims(msg), inlined
                if is_echo(msg):
                    continue                             # our own frame back: logged when it was sent
                self.errors["own_id_conflict"] += 1      # someone else speaks with one of our node ids
                self._log(msg)
                for callback in self.on_conflict:
                    callback(msg.arbitration_id & 0x7F, "a frame with a node id of the bench that the bench did "
                             "not send (another bench or a rogue node on the bus)")
                continue
            transfer = feed(msg)
            self._log(msg)                               # after reassembly, which keeps the wall-clock time
            if transfer is not None:
                if transfer.source_node_id not in _KNOWN_NODES:
                    self._unknown(transfer)
                if transfer.request and transfer.dest_node_id in own:
                    self._serve(transfer)                # a service request to one of our nodes
                    continue
                return transfer

    def _skip_echo(self, datagram: bytes) -> bool:
        """The next echo, known by its bytes (:class:`DatagramLink`): counted, never decoded (its frame
        was logged when it was sent)."""
        if self.identity.is_echo_datagram(datagram):
            self.frames_received += 1
            return True
        return False

    def _serve(self, request: Transfer) -> None:
        """Answer a GetNodeInfo request to one of the bench's nodes as that node (see the module doc)."""
        if request.data_type_id != ids.ServiceTypeId.GET_NODE_INFO:
            return
        node_id = request.dest_node_id
        status = self._node_status.get(node_id)
        health, mode, vendor = (status.health, status.mode, status.vendor_specific_status_code) if status else (0, 0, 0)
        info = node_info(info_name(node_id), uptime_s=self.clock(), health=health, mode=mode, vendor_status=vendor)
        self._send(node_id, service_frames(info, source_node_id=node_id, dest_node_id=request.source_node_id,
                                           transfer_id=request.transfer_id, priority=request.priority,
                                           request=False, fd=self.fd))

    def echoed_through(self) -> int | None:
        """How many of the frames sent have come back (or were passed by a later echo, or forgotten):
        the bus position the bench's socket has read up to; None on a bus that echoes nothing."""
        return self.frames_sent - len(self._echoes) if self.frames_echoed else None

    def kernel_drops(self) -> int | None:
        """Datagrams the kernel dropped on the bench's socket since the run opened its bus (its
        receive buffer was full: overload); None where the bus cannot say."""
        return kernel_drops(self.bus)

    def socket_counters(self) -> dict:
        """For summary.json: the receive buffer the kernel granted (bytes) and :meth:`kernel_drops`."""
        return {"receive_buffer_bytes": receive_buffer_bytes(self.bus), "kernel_drops": self.kernel_drops()}

    def overload_note(self) -> str:
        """Why an answer may be missing, if the kernel dropped datagrams ('' if it dropped none)."""
        drops = self.kernel_drops()
        return (f"; the kernel dropped {drops} datagrams on the bench's socket since the run started (receive "
                "buffer full: the bus is overloaded, samples or answers may be lost)") if drops else ""

    def _unknown(self, transfer: Transfer) -> None:
        """A transfer from a node id the bus does not define: counted (``errors["unknown_node"]``,
        :attr:`unknown_sources`), logged once per node id, and still delivered."""
        node = transfer.source_node_id
        self.errors["unknown_node"] += 1
        self.unknown_sources[node] = self.unknown_sources.get(node, 0) + 1
        if self.unknown_sources[node] == 1:
            log.warning("transfer from unknown node id %d (%s)", node, transfer.type_name)
