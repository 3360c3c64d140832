"""A DroneCAN node on a python-can bus: publish messages, receive transfers.

A :class:`Node` is the bench's replacement for ``dronecan.node.Node``: no
driver layer, no wall-clock scheduler.  Whoever owns the node calls
:meth:`Node.publish` and :meth:`Node.receive`; time-driven duties
(:class:`NodeStatusClock`, :class:`NodeMonitor`) take the simulated time as an
argument.

Every frame the node reads (its own echoes too, which udp_multicast (hop_limit=0) always
returns and other buses return because :func:`bench.canbus.bus.open_bus` asks
for them) goes to the node's python-can listeners first, so a logger on one
node records the whole bus in bus order.  The node itself ignores its own
transfers, recognised by the source node id in the CAN id without decoding (on
the default bus, with no listener, by the bytes of the datagram it sent:
:mod:`bench.canbus.datagram`); a frame with its node id that it did not send
(another node on the bus uses the same id: a node-id conflict, which DroneCAN
asks every node to detect) is
counted in ``errors["own_id_conflict"]``, logged once and ignored (the transfer
ids and this check are :class:`bench.canbus.identity.NodeIdentity`, shared with
the bench's port).  A datagram that is not a CAN frame is counted too
(:func:`bench.canbus.wait.recv_counted`).
"""
from __future__ import annotations

import logging
import time
from typing import Any, Iterable, Sequence

import can
import dronecan
from dronecan.transport import get_dronecan_data_type

from bench import __version__
from bench.canbus import codec, ids, wait
from bench.canbus.bus import carries_fd
from bench.canbus.clock import RateClock
from bench.canbus.datagram import link_for
from bench.canbus.identity import NodeIdentity

log = logging.getLogger(__name__)

#: DroneCAN: a node is offline when no NodeStatus came for this long (s).
OFFLINE_TIMEOUT_S = 3.0
_KNOWN_NODES = frozenset(int(n) for n in ids.NodeId)


def service_frames(payload: Any, *, source_node_id: int, dest_node_id: int, transfer_id: int, priority: int,
                   request: bool, fd: bool = False) -> list[can.Message]:
    """The frames of a service transfer (a dronecan request or response value), as dronecan makes them.
    Services are rare on this bus (uavcan.protocol.GetNodeInfo before t = 0), so stock dronecan does it."""
    transfer = dronecan.transport.Transfer(payload=payload, source_node_id=source_node_id, dest_node_id=dest_node_id,
                                           transfer_id=transfer_id & 0x1F, transfer_priority=priority,
                                           request_not_response=request, service_not_message=True, canfd=fd)
    return [can.Message(arbitration_id=f.message_id, data=f.bytes, is_extended_id=True, is_fd=fd, bitrate_switch=fd)
            for f in transfer.to_frames()]


def software_version() -> tuple[int, int]:
    """The bench's version as GetNodeInfo's software_version (major, minor)."""
    major, minor = (int(part) for part in (__version__.split(".") + ["0"])[:2])
    return major, minor


def node_info(name: str, *, uptime_s: float = 0.0, health: int = 0, mode: int = 0, vendor_status: int = 0):
    """A uavcan.protocol.GetNodeInfo response: ``name``, the bench's software version (major.minor)
    and the node's status (NodeStatus fields: uptime in whole seconds, health, mode)."""
    response = dronecan.uavcan.protocol.GetNodeInfo.Response()
    response.name = name
    response.software_version.major, response.software_version.minor = software_version()
    response.status.uptime_sec = int(uptime_s)
    response.status.health, response.status.mode = health, mode
    response.status.vendor_specific_status_code = vendor_status
    return response


class Node:
    """One node id on one bus (a context manager that shuts the bus down)."""

    def __init__(self, bus: can.BusABC, node_id: int, *, listeners: Sequence[can.Listener] = ()) -> None:
        if not 1 <= int(node_id) <= 127:
            raise ValueError(f"Node: node_id must be 1..127, got {node_id}")
        self.bus = bus
        self.node_id = int(node_id)
        self.listeners = list(listeners)
        self._reassembler = codec.Reassembler()
        #: Reassembly errors (see :class:`codec.Reassembler`), ``unknown_node``: transfers
        #: from node ids not in ``ids.NodeId`` (delivered all the same), ``own_id_conflict``
        #: and ``bad_datagram`` (see the module doc).
        self.errors = self._reassembler.errors
        self.identity = NodeIdentity([self.node_id])
        #: CAN FD frames if the bus was opened for FD, else classic ones.
        self.fd = carries_fd(bus)
        self._link = link_for(bus)          # the default bus: own echoes known by their bytes (no listener)

    # ------------------------------------------------------------------ sending
    def publish(self, payload: Any, *, priority: int = ids.PRIORITY_MEDIUM, transfer_id: int | None = None) -> None:
        """Broadcast one message (transfer id counted per data type, mod 32; a given
        ``transfer_id`` is used as it is and leaves the count alone)."""
        if transfer_id is None:
            transfer_id = self.identity.next_transfer_id(self.node_id, get_dronecan_data_type(payload).default_dtid)
        for frame in codec.encode(payload, source_node_id=self.node_id, transfer_id=transfer_id, priority=priority,
                                  fd=self.fd):
            self._send(frame)

    def _send(self, frame: can.Message) -> None:
        """Send one frame and remember it (and its datagram, on the default bus) to know its echo."""
        if self._link is None:
            self.bus.send(frame)
            self.identity.sent(frame)
        else:
            self.identity.sent(frame, self._link.send(frame))

    def respond(self, request: codec.Transfer, payload: Any) -> None:
        """Answer a service request addressed to this node (same transfer id and priority)."""
        for frame in service_frames(payload, source_node_id=self.node_id, dest_node_id=request.source_node_id,
                                    transfer_id=request.transfer_id, priority=request.priority, request=False,
                                    fd=self.fd):
            self._send(frame)                   # its echo is ours, not a node-id conflict

    def request(self, dest_node_id: int, payload: Any, *, priority: int = ids.PRIORITY_LOW) -> int:
        """Send a service request (a dronecan ``...Request()`` value) to ``dest_node_id``; returns its
        transfer id (counted per service type and destination, mod 32)."""
        dest_node_id = int(dest_node_id)
        transfer_id = self.identity.next_transfer_id(self.node_id, get_dronecan_data_type(payload).default_dtid,
                                                     dest_node_id)
        for frame in service_frames(payload, source_node_id=self.node_id, dest_node_id=dest_node_id,
                                    transfer_id=transfer_id, priority=priority, request=True, fd=self.fd):
            self._send(frame)
        return transfer_id

    # ------------------------------------------------------------------ receiving
    def receive(self, timeout: float | None = None) -> codec.Transfer | None:
        """The next complete transfer from another node, or None after ``timeout`` s.

        ``timeout`` is an I/O wait on the wall clock (None: wait forever, 0: poll).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        remaining = timeout
        while True:
            skip = None if self.listeners else self._skip_echo          # listeners see every frame
            frame = wait.recv_counted(self.bus, remaining, self.errors, link=self._link, skip=skip)
            if frame is None:
                return None
            transfer = self.accept(frame)
            if transfer is not None:
                return transfer
            if deadline is not None:
                remaining = max(0.0, deadline - time.monotonic())

    def _skip_echo(self, datagram: bytes) -> bool:
        """This node's next echo, known by its bytes: never decoded."""
        return self.identity.is_echo_datagram(datagram)

    def accept(self, frame: can.Message) -> codec.Transfer | None:
        """Process one frame read from the bus: listeners, own-frame filter, reassembly."""
        for listener in self.listeners:
            listener.on_message_received(frame)
        if self.identity.claims(frame):
            if not self.identity.is_echo(frame):
                self._conflict(frame)
            return None
        transfer = self._reassembler.feed(frame)
        if transfer is not None and transfer.source_node_id not in _KNOWN_NODES:
            self.errors["unknown_node"] += 1
        return transfer

    def _conflict(self, frame: can.Message) -> None:
        self.errors["own_id_conflict"] += 1
        if self.errors["own_id_conflict"] == 1:
            log.warning("node-id conflict: another node on the bus sends as node %d (a frame this node did not "
                        "send: %s); counting them as 'own_id_conflict'", self.node_id, frame)

    def drain(self) -> list[codec.Transfer]:
        """Every transfer already waiting on the bus (does not block)."""
        out = []
        while (transfer := self.receive(0.0)) is not None:
            out.append(transfer)
        return out

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Stop the listeners and shut the bus down (safe to call twice)."""
        for listener in self.listeners:
            listener.stop()
        self.listeners = []
        self.bus.shutdown()

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class NodeStatusClock:
    """Publishes uavcan.protocol.NodeStatus once per ``period_s`` of simulated time."""

    def __init__(self, node: Node, period_s: float = 1.0) -> None:
        if period_s <= 0:
            raise ValueError(f"NodeStatusClock: period_s must be > 0 s, got {period_s}")
        self.node = node
        self.period_s = period_s
        self._clock = RateClock.every(period_s)

    def due(self, sim_time_s: float) -> bool:
        """Whether :meth:`tick` at ``sim_time_s`` would publish (so the caller can skip working out the health)."""
        return self._clock.pending(sim_time_s)

    def tick(self, sim_time_s: float, health: int = 0, mode: int = 0, vendor_status: int = 0) -> bool:
        """Publish if a period has passed since the last NodeStatus (a long gap: no burst); True if it did.

        ``health``/``mode`` are NodeStatus constants (0: HEALTH_OK, MODE_OPERATIONAL);
        ``uptime_sec`` is the simulated time in whole seconds.
        """
        if not self._clock.due(sim_time_s):
            return False
        self.node.publish(
            codec.message(
                ids.DataTypeId.NODE_STATUS,
                uptime_sec=int(sim_time_s),
                health=health,
                mode=mode,
                vendor_specific_status_code=vendor_status,
            ),
            priority=ids.PRIORITY_LOW,
        )
        return True


class NodeMonitor:
    """Which nodes are alive, from their NodeStatus, on simulated time.

    A node is online from its first NodeStatus until ``timeout_s`` of
    simulated time pass without one (DroneCAN: 3 s).  ``expected`` nodes that
    never spoke count as offline once ``timeout_s`` has passed since the
    monitor's first observation.
    """

    def __init__(self, expected: Iterable[int] = (), timeout_s: float = OFFLINE_TIMEOUT_S) -> None:
        self.expected = frozenset(int(n) for n in expected)
        self.timeout_s = timeout_s
        self.last_seen_s: dict[int, float] = {}
        self.last_status: dict[int, Any] = {}
        self._start_s: float | None = None

    def handle(self, transfer: codec.Transfer, sim_time_s: float) -> bool:
        """Note one received transfer; True if it was a NodeStatus."""
        self._start(sim_time_s)
        if transfer.data_type_id != ids.DataTypeId.NODE_STATUS:
            return False
        self.last_seen_s[transfer.source_node_id] = sim_time_s
        self.last_status[transfer.source_node_id] = transfer.payload
        return True

    def _start(self, sim_time_s: float) -> None:
        if self._start_s is None:
            self._start_s = sim_time_s

    def online(self, sim_time_s: float) -> set[int]:
        return {n for n, seen in self.last_seen_s.items() if sim_time_s - seen <= self.timeout_s}

    def offline(self, sim_time_s: float) -> set[int]:
        """Nodes silent for more than ``timeout_s`` (and expected ones never heard, after that long)."""
        self._start(sim_time_s)
        silent = {n for n, seen in self.last_seen_s.items() if sim_time_s - seen > self.timeout_s}
        if sim_time_s - self._start_s > self.timeout_s:
            silent |= self.expected - set(self.last_seen_s)
        return silent

    def health(self, node_id: int) -> int | None:
        """Last reported health of a node (NodeStatus HEALTH_*), None if never heard."""
        status = self.last_status.get(node_id)
        return None if status is None else status.health
