"""Who a bus endpoint is: the node ids it speaks for, its transfer ids, and which frames are its own.

Both ends of the bench's bus that send, :class:`bench.canbus.node.Node` (one node id: the
controller, tools) and :class:`bench.cosim.port.BenchPort` (every emulated node at once), keep
one :class:`NodeIdentity`:

* transfer ids, counted mod 32 per (source node, data type, destination) as DroneCAN asks
  (a message has no destination: None);
* the frames sent, until their echo comes back: a bus returns a node's own frames
  (udp_multicast with hop_limit=0 always, the others because :func:`bench.canbus.bus.open_bus`
  asks for them), and a frame with one of the node ids that is not one of those is another
  node using the same id (a node-id conflict, which DroneCAN asks every node to detect).

Echoes come back in the order the frames were sent; one that does not (lost, or a bus that
echoes nothing) is passed by the next, and is forgotten once ``KEPT`` frames were sent after it.
Where the endpoint knows the datagram a frame went out as (:mod:`bench.canbus.datagram`), the
next echo is also known by those bytes alone (:meth:`NodeIdentity.is_echo_datagram`): the frame
need not be decoded to be recognised.
"""
from __future__ import annotations

import collections
from typing import Iterable

import can


class NodeIdentity:
    """The node ids an endpoint sends as, its transfer-id counters and its frames awaiting their echo."""

    #: Frames remembered until their echo comes back (a bus that echoes nothing forgets them).
    KEPT = 4096
    #: Echoes of frames sent before the one that came back are taken as lost after this many.
    LOOK_AHEAD = 64

    def __init__(self, node_ids: Iterable[int]) -> None:
        self.own = frozenset(int(n) for n in node_ids)
        #: (arbitration id, data) of the frames sent whose echo has not come back, oldest first.
        self.echoes: collections.deque = collections.deque(maxlen=self.KEPT)
        #: the datagram of each frame in ``echoes`` (None where not known), in step with it.
        self.datagrams: collections.deque = collections.deque(maxlen=self.KEPT)
        #: Frames sent whose echo came back, or was passed by a later one.
        self.echoed = 0
        self._transfer_ids: dict[tuple[int, int, int | None], int] = {}

    def next_transfer_id(self, source_node_id: int, data_type_id: int, dest_node_id: int | None = None) -> int:
        """The transfer id of the next transfer of this kind (0..31, then 0 again)."""
        key = (source_node_id, data_type_id, dest_node_id)
        transfer_id = self._transfer_ids.get(key, 0)
        self._transfer_ids[key] = (transfer_id + 1) & 0x1F
        return transfer_id

    def sent(self, frame: can.Message, datagram: bytes | None = None) -> None:
        """Remember a frame that went out (as ``datagram``, if known), to know its echo."""
        self.echoes.append((frame.arbitration_id, bytes(frame.data)))
        self.datagrams.append(datagram)

    def is_echo_datagram(self, datagram: bytes) -> bool:
        """Whether ``datagram`` is, byte for byte, the datagram of the next frame awaiting its echo
        (then that frame's echo is in, as :meth:`is_echo` would find it)."""
        datagrams = self.datagrams
        if datagrams and datagrams[0] == datagram:
            datagrams.popleft()
            self.echoes.popleft()
            self.echoed += 1
            return True
        return False

    def claims(self, frame: can.Message) -> bool:
        """Whether ``frame`` carries one of our node ids as its source (ours, or a conflict)."""
        return frame.is_extended_id and (frame.arbitration_id & 0x7F) in self.own

    def is_echo(self, frame: can.Message) -> bool:
        """Whether ``frame`` is one of the next frames sent (those sent before it lost their echo)."""
        key, echoes = (frame.arbitration_id, bytes(frame.data)), self.echoes
        for index, sent in enumerate(echoes):
            if sent == key:
                for _ in range(index + 1):
                    echoes.popleft()
                    self.datagrams.popleft()
                self.echoed += index + 1
                return True
            if index >= self.LOOK_AHEAD:
                break
        return False
