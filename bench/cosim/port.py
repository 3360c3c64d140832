"""The bench's connection to the bus: it speaks for all the emulated nodes at once.

One python-can bus carries the frames of every restbus node (ESCs, gripper,
sensors, pilot station), each with its own node id and transfer-id counters.
Every frame the socket delivers, the bench's own echoes included, goes to the
listeners first (the CAN log records the bus in bus order), then transfers
from other nodes come out of :meth:`BenchPort.receive`.

Outgoing frames pass through ``tx_filters`` (bus faults: drop, delay,
corrupt, silence), each ``f(t, node_id, frames) -> frames``.
"""
from __future__ import annotations

import logging
from typing import Callable, Iterable, Sequence

import can

from ..canbus import ids, wait
from ..canbus.bus import carries_fd
from ..canbus.codec import Reassembler, Transfer, encode, get_dronecan_data_type

log = logging.getLogger(__name__)
_KNOWN_NODES = frozenset(int(n) for n in ids.NodeId)

TxFilter = Callable[[float, int, list], list]


class BenchPort:
    """Publish as any bench node, receive what the others say."""

    def __init__(self, bus: can.BusABC, own_node_ids: Iterable[int], clock: Callable[[], float],
                 listeners: Sequence[can.Listener] = ()):
        self.bus = bus
        self.own = frozenset(int(n) for n in own_node_ids)
        self.clock = clock
        self.listeners = list(listeners)
        self.tx_filters: list[TxFilter] = []
        self.reassembler = Reassembler()
        self._transfer_ids: dict[tuple[int, int], int] = {}
        self.frames_sent = 0
        self.frames_received = 0
        self.unknown_sources: dict[int, int] = {}
        self.fd = carries_fd(bus)

    @property
    def errors(self):
        return self.reassembler.errors

    def publish(self, node_id: int, payload, priority: int) -> bool:
        """Send one message as ``node_id``; True if all its frames went out untouched by a fault."""
        dtid = get_dronecan_data_type(payload).default_dtid
        key = (node_id, dtid)
        tid = self._transfer_ids.get(key, 0)
        self._transfer_ids[key] = (tid + 1) & 0x1F
        frames = sent = encode(payload, source_node_id=node_id, transfer_id=tid, priority=priority, fd=self.fd)
        if self.tx_filters:
            t = self.clock()
            for f in self.tx_filters:
                sent = f(t, node_id, sent)
        for frame in sent:
            self.bus.send(frame)
        self.frames_sent += len(sent)
        return len(sent) == len(frames) and all(a is b for a, b in zip(sent, frames))

    def send_raw(self, frames: Iterable[can.Message]) -> None:
        """Frames that a filter held back (delay fault) go out now."""
        for frame in frames:
            self.bus.send(frame)
            self.frames_sent += 1

    def receive(self, timeout: float | None) -> Transfer | None:
        """The next complete transfer from a node that is not the bench (None on timeout).

        ``timeout=0`` polls: it returns None as soon as the socket is empty.
        """
        bus, listeners, feed, own = self.bus, self.listeners, self.reassembler.feed, self.own
        while True:
            msg = wait.recv(bus, timeout)
            if msg is None:
                return None
            self.frames_received += 1
            for listener in listeners:
                listener.on_message_received(msg)
            if (msg.arbitration_id & 0x7F) in own:
                continue
            transfer = feed(msg)
            if transfer is not None:
                if transfer.source_node_id not in _KNOWN_NODES:
                    self._unknown(transfer)
                return transfer

    def _unknown(self, transfer: Transfer) -> None:
        """A transfer from a node id the bus does not define: counted (``errors["unknown_node"]``,
        :attr:`unknown_sources`), logged once per node id, and still delivered."""
        node = transfer.source_node_id
        self.errors["unknown_node"] += 1
        self.unknown_sources[node] = self.unknown_sources.get(node, 0) + 1
        if self.unknown_sources[node] == 1:
            log.warning("transfer from unknown node id %d (%s)", node, transfer.type_name)
