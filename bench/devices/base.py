"""What every emulated device (restbus node) of the bench looks like.

Devices are pure models on simulated time: no bus I/O, no wall clock.  The
co-simulation master drives each one per communication step::

    for transfer in node.drain():          # commands from the bus
        device.handle(transfer, t)
    device.step(t, h)                      # physics from t to t + h (s)
    for out in device.messages(t + h):     # what the device publishes now
        node.publish(out.payload, priority=out.priority)

``messages`` includes uavcan.protocol.NodeStatus once per second of simulated
time, as every DroneCAN node sends it.
"""
from __future__ import annotations

import abc
import math
from typing import Any, NamedTuple

from bench.canbus import codec, ids

HEALTH_OK = 0
HEALTH_WARNING = 1
HEALTH_ERROR = 2
MODE_OPERATIONAL = 0


class Outgoing(NamedTuple):
    """A message a device wants published, with its transfer priority."""

    payload: Any
    priority: int


class RateClock:
    """Says when a periodic output is due, on simulated time.

    Due at ``t0, t0 + 1/rate_hz, ...`` where ``t0`` is the first time asked;
    counts periods (no accumulated rounding), tolerates 1 ns of float noise,
    and after a gap resumes from the current time instead of bursting.
    """

    def __init__(self, rate_hz: float) -> None:
        if not (rate_hz > 0 and math.isfinite(rate_hz)):
            raise ValueError(f"RateClock: rate_hz must be a positive number (Hz), got {rate_hz!r}")
        self.period_s = 1.0 / rate_hz
        self._t0: float | None = None
        self._k = 0
        self._next_s = -math.inf          # t0 + k period, less the 1 ns tolerance

    def due(self, t: float) -> bool:
        if t < self._next_s:
            return False
        if self._t0 is None:
            self._t0, self._k = t, 1
        else:
            self._k += 1
            if t + 1e-9 >= self._t0 + self._k * self.period_s:  # fell behind by a whole period: skip ahead
                self._t0, self._k = t, 1
        self._next_s = self._t0 + self._k * self.period_s - 1e-9
        return True


class Device(abc.ABC):
    """A restbus node: ``handle`` commands, ``step`` physics, ``messages`` to publish."""

    def __init__(self, node_id: int, *, node_status_period_s: float = 1.0) -> None:
        self.node_id = int(node_id)
        self._node_status = RateClock(1.0 / node_status_period_s)

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        """Take a received transfer at simulated time ``t`` (s); True if it concerned this device."""
        return False

    def step(self, t: float, h: float) -> None:
        """Advance the device's physics from ``t`` to ``t + h`` (s)."""

    @abc.abstractmethod
    def outputs(self, t: float) -> list[Outgoing]:
        """The device's own messages due at ``t`` (s)."""

    def health(self) -> int:
        """NodeStatus health (HEALTH_OK, HEALTH_WARNING, HEALTH_ERROR)."""
        return HEALTH_OK

    def messages(self, t: float) -> list[Outgoing]:
        """Everything due at ``t``: the device's outputs and its 1 Hz NodeStatus."""
        out = self.outputs(t)
        if self._node_status.due(t):
            status = codec.message(ids.DataTypeId.NODE_STATUS, uptime_sec=int(t), health=self.health(),
                                   mode=MODE_OPERATIONAL)
            out.append(Outgoing(status, ids.PRIORITY_LOW))
        return out
