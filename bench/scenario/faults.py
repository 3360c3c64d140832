"""Faults a scenario injects: declared with a kind, a start time and parameters.

Each kind is a small frozen dataclass registered by name in :data:`FAULT_KINDS`;
``[[faults]]`` tables are validated against it when the scenario loads.  The
co-simulation master applies them (bench/cosim/injector.py); a fault of a device
names its node (``node_id``, a :class:`bench.canbus.ids.NodeId`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..canbus import ids
from .schema import ScenarioError, parse, rule

FAULT_KINDS: dict[str, type["Fault"]] = {}


def fault_kind(name: str):
    """Class decorator: register a fault kind under ``name``."""
    def register(cls):
        cls.kind = name
        FAULT_KINDS[name] = cls
        return cls
    return register


@dataclass(frozen=True)
class Fault:
    """Common part: active from ``start_s`` for ``duration_s`` of simulated time."""

    start_s: float = field(metadata=rule(float, "s", minimum=0.0))
    duration_s: float = field(default=math.inf, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True))
    kind = "fault"

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.start_s + self.duration_s


#: The node names a fault may name (bench/canbus/ids.py: NodeId): the ESCs, the gripper, the sensors, the pilot.
NODES = tuple(ids.node_name(n) for n in (*ids.ESC_NODES, ids.NodeId.GRIPPER, *ids.SENSOR_NODES, ids.NodeId.PILOT))
SENSORS = tuple(ids.node_name(n) for n in ids.SENSOR_NODES)


class OnEsc:
    """A fault of the ESC of thruster ``index`` (1-4)."""

    @property
    def node_id(self) -> ids.NodeId:
        return ids.ESC_NODES[self.index - 1]


class OnSensor:
    """A fault of the sensor node named ``sensor``."""

    @property
    def node_id(self) -> ids.NodeId:
        return ids.node_by_name(self.sensor)


class OnGripper:
    """A fault of the gripper board."""

    node_id = ids.NodeId.GRIPPER


@fault_kind("bus_drop")
@dataclass(frozen=True)
class BusDrop(Fault):
    """Each frame the bench sends is dropped with probability ``rate``."""
    rate: float = field(default=0.1, metadata=rule(float, "1", minimum=0.0, maximum=1.0))


@fault_kind("bus_delay")
@dataclass(frozen=True)
class BusDelay(Fault):
    """Frames the bench sends are held back by ``delay_s`` of simulated time, in order; what is
    still held when the fault ends goes out at once."""
    delay_s: float = field(default=0.02, metadata=rule(float, "s", minimum=0.0, maximum=5.0))


@fault_kind("bus_corrupt")
@dataclass(frozen=True)
class BusCorrupt(Fault):
    """Each frame the bench sends gets one random bit of its payload flipped (never the tail byte)
    with probability ``rate``; multi-frame transfers are caught by their CRC, single frames are not."""
    rate: float = field(default=0.05, metadata=rule(float, "1", minimum=0.0, maximum=1.0))


@fault_kind("node_silent")
@dataclass(frozen=True)
class NodeSilent(Fault):
    """A bench node stops sending anything (NodeStatus included): offline for DroneCAN after 3 s."""
    node: str = field(default="esc1", metadata=rule(str, choices=NODES))

    @property
    def node_id(self) -> ids.NodeId:
        return ids.node_by_name(self.node)


@fault_kind("esc_dead")
@dataclass(frozen=True)
class EscDead(OnEsc, Fault):
    """Thruster ``index`` (1-4) stops turning; its ESC keeps reporting."""
    index: int = field(default=1, metadata=rule(int, minimum=1, maximum=4))


@fault_kind("esc_stuck")
@dataclass(frozen=True)
class EscStuck(OnEsc, Fault):
    """Thruster ``index`` stays at ``rpm`` whatever it is told."""
    index: int = field(default=1, metadata=rule(int, minimum=1, maximum=4))
    rpm: float = field(default=1000.0, metadata=rule(float, "rpm", minimum=-4000.0, maximum=4000.0))


@fault_kind("esc_errors")
@dataclass(frozen=True)
class EscErrors(OnEsc, Fault):
    """ESC ``index`` reports a rising error_count, ``rate_per_s`` per second."""
    index: int = field(default=1, metadata=rule(int, minimum=1, maximum=4))
    rate_per_s: float = field(default=10.0, metadata=rule(float, "1/s", minimum=0.0, exclusive_minimum=True))


@fault_kind("sensor_dropout")
@dataclass(frozen=True)
class SensorDropout(OnSensor, Fault):
    """The sensor publishes nothing."""
    sensor: str = field(default="ahrs", metadata=rule(str, choices=SENSORS))


@fault_kind("sensor_freeze")
@dataclass(frozen=True)
class SensorFreeze(OnSensor, Fault):
    """The sensor keeps publishing its last value."""
    sensor: str = field(default="ahrs", metadata=rule(str, choices=SENSORS))


@fault_kind("sensor_bias")
@dataclass(frozen=True)
class SensorBias(OnSensor, Fault):
    """A bias step: ``bias`` rad/s on every gyro axis (ahrs) or Pa (depth)."""
    sensor: str = field(default="depth", metadata=rule(str, choices=SENSORS))
    bias: float = field(default=500.0, metadata=rule(float, "rad/s or Pa"))


@fault_kind("gripper_fail_close")
@dataclass(frozen=True)
class GripperFailClose(OnGripper, Fault):
    """The gripper ignores close commands."""


@fault_kind("gripper_open")
@dataclass(frozen=True)
class GripperOpen(OnGripper, Fault):
    """The gripper opens by itself at ``start_s`` (dropping what it carries) and stays open while active."""


@fault_kind("controller_kill")
@dataclass(frozen=True)
class ControllerKill(Fault):
    """The bench kills the controller process (SIGKILL) at ``start_s``."""


@fault_kind("controller_hang")
@dataclass(frozen=True)
class ControllerHang(Fault):
    """The bench freezes the controller process (SIGSTOP) at ``start_s``, and lets it go (SIGCONT) at
    the end.  In lockstep simulated time waits for it, so the run ends after ``lockstep_timeout_s``."""


def parse_fault(table: Any, path, where: str) -> Fault:
    """Build one ``[[faults]]`` table into its registered kind."""
    if not isinstance(table, Mapping):
        raise ScenarioError(path, where, "a table", table)
    kind = table.get("kind")
    if not isinstance(kind, str) or kind not in FAULT_KINDS:
        raise ScenarioError(path, f"{where}.kind", "one of " + ", ".join(sorted(FAULT_KINDS)), kind)
    rest = {k: v for k, v in table.items() if k != "kind"}
    return parse(FAULT_KINDS[kind], rest, path, where)
