"""What every emulated device (restbus node) of the bench looks like.

Devices are pure models on simulated time: no bus I/O, no wall clock.  A
device is one DroneCAN node: it has a node id (:class:`bench.canbus.ids.NodeId`),
declares the data type ids it takes (:attr:`Device.accepts`) and exposes its
fault hooks as typed methods and attributes (e.g. ``EscModel.force_rpm``, a
sensor's ``mode`` and ``bias``).  The restbus (:mod:`bench.cosim.restbus`)
holds a list of devices and, per communication step at t_k:

1. ``sense(y)``: sensors take the plant outputs y(t_k);
2. ``samples(t_k)`` of every device, then ``messages(t_k)`` of every device:
   what it publishes (samples: what the controller's answer depends on, sent
   first; messages: status traffic, which includes uavcan.protocol.NodeStatus
   once per second of simulated time, as every DroneCAN node sends it);
3. ``step(t_k, h)``: physics from t_k to t_k + h (s), while the controller computes;
4. ``handle(transfer, t_k)`` for what arrives of a data type in ``accepts``.

Every emulated node answers uavcan.protocol.GetNodeInfo: the bench's port does it for
them (:class:`bench.cosim.port.BenchPort`), with the name :func:`info_name` and the
status of the node's last NodeStatus.
"""
from __future__ import annotations

from typing import Any, NamedTuple

from bench.canbus import codec, ids
from bench.canbus.clock import RateClock  # noqa: F401  (the devices' clock, re-exported)

HEALTH_OK = 0
HEALTH_WARNING = 1
HEALTH_ERROR = 2
MODE_OPERATIONAL = 0
#: What the bench's nodes call themselves in GetNodeInfo: ``udrobot.bench.esc1``, ...
INFO_NAME_PREFIX = "udrobot.bench"


def info_name(node_id: int) -> str:
    """The GetNodeInfo name of an emulated node (``udrobot.bench.esc1``; the bench's own node
    id, ``ids.NodeId.BENCH``, is ``udrobot.bench``)."""
    if node_id == ids.NodeId.BENCH:
        return INFO_NAME_PREFIX
    known = int(node_id) in ids.NodeId._value2member_map_
    return f"{INFO_NAME_PREFIX}.{ids.node_name(node_id) if known else f'node{int(node_id)}'}"


class Outgoing(NamedTuple):
    """A message a device wants published, with its transfer priority."""

    payload: Any
    priority: int


class Device:
    """A restbus node: ``handle`` commands, ``step`` physics, ``samples`` and ``messages`` to publish."""

    #: Data type ids this node acts on (the restbus dispatches only these to it).
    accepts: frozenset[int] = frozenset()

    def __init__(self, node_id: ids.NodeId, *, node_status_period_s: float = 1.0) -> None:
        self.node_id = ids.NodeId(node_id)
        self._node_status = RateClock.every(node_status_period_s)

    @property
    def name(self) -> str:
        """The node's name, as scenarios write it (``esc1``, ``gripper``, ``ahrs``...)."""
        return self.node_id.name.lower()

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        """Take a received transfer at simulated time ``t`` (s); True if it concerned this device."""
        return False

    def sense(self, y) -> None:
        """Take the plant outputs y(t) (a sequence indexed by ``bench.fmu.INDEX``); sensors override it."""

    def step(self, t: float, h: float) -> None:
        """Advance the device's physics from ``t`` to ``t + h`` (s)."""

    def outputs(self, t: float) -> list[Outgoing]:
        """The device's own messages due at ``t`` (s)."""
        return []

    def health(self) -> int:
        """NodeStatus health (HEALTH_OK, HEALTH_WARNING, HEALTH_ERROR)."""
        return HEALTH_OK

    def samples(self, t: float) -> list[Outgoing]:
        """What the controller's answer to the step at ``t`` depends on (sent before any ``messages``)."""
        return []

    def messages(self, t: float) -> list[Outgoing]:
        """Everything else due at ``t``: the device's outputs and its 1 Hz NodeStatus."""
        out = self.outputs(t)
        if self._node_status.due(t):
            out.append(Outgoing(self.node_status(t), ids.PRIORITY_LOW))
        return out

    def node_status(self, t: float) -> codec.Record:
        return codec.message(ids.DataTypeId.NODE_STATUS, uptime_sec=int(t), health=self.health(),
                             mode=MODE_OPERATIONAL)
