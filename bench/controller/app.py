"""The controller as a process on the bus: ``python -m bench.controller --bus SPEC``.

Reads udrobot.PilotSetpoint, air_data.StaticPressure, ahrs.Solution, esc.Status,
uavcan.protocol.NodeStatus and hardpoint.Status; for every ahrs.Solution it
publishes, in this order,

1. hardpoint.Command  when the pilot's gripper request changes, and again every 1 s,
2. udrobot.ControllerStatus  at ``status_rate_hz`` (10 Hz) of simulated time,
3. uavcan.protocol.NodeStatus  at 1 Hz of simulated time (uptime = simulated s),
4. esc.RawCommand  exactly one, always last: the bench's lockstep barrier.

In failsafe (AHRS silent for more than 0.5 s of simulated time) the same sequence,
with a zero RawCommand, answers every PilotSetpoint.  At most one sequence goes out
per simulated instant: a sample stamped with a time already answered (the AHRS
sample that ends an outage, after the failsafe reply to the setpoint of the same
step) updates the controller but sends nothing, so the bench's barrier stays one
RawCommand per step whatever the order of the messages.

Until the first timestamped message arrives there is no simulated time: the node
announces itself with NodeStatus (uptime 0, MODE_INITIALIZATION) at start and then
every ``announce_s`` of wall-clock I/O wait, so that a bench can see it is up.  This
is the only use of the wall clock, and it ends when the simulation starts (the first sensor sample or
setpoint: real ESCs talking before the bench starts do not end it).

A hostile or overloaded bus does not stop the node: a datagram that is not a CAN
frame, a frame that does not decode and a frame sent as this node by another node
(a node-id conflict) are counted by kind and logged once (:class:`Node`); the
datagrams the kernel dropped because the receive buffer was full are logged as
overload, looked at every 400 transfers (about a simulated second), while their count grows.  The counts are logged
when the node stops.

SIGTERM and SIGINT end the loop; the bus is closed and the process exits 0.
"""
from __future__ import annotations

import argparse
import collections
import logging
import signal
import sys
import threading
import time
from typing import Callable, Sequence

import can
import dronecan

from bench import __version__

from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, kernel_drops, open_bus, receive_buffer_bytes
from bench.canbus.codec import Transfer
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.clock import RateClock
from bench.canbus.node import Node, NodeStatusClock
from bench.controller.config import ConfigError, ControllerConfig, load_config
from bench.controller.core import Command, Controller, Setpoint
from bench.controller.schedule import OnChange
from bench.tomlwrite import value as toml_value

log = logging.getLogger("bench.controller")

#: NodeStatus.MODE_INITIALIZATION: announced at start-up, before any sample
MODE_INITIALIZATION = 1
#: NodeStatus.MODE_OPERATIONAL
MODE_OPERATIONAL = 0
#: udrobot.PilotSetpoint.gripper -> hardpoint.Command.command
GRIPPER_COMMANDS = {False: ids.GRIPPER_RELEASE, True: ids.GRIPPER_GRIP}


def _constant(data_type_id: DataTypeId, name: str) -> int:
    """A constant of a DSDL type (the DSDL file is its one definition)."""
    return next(int(c.value) for c in codec.data_type(data_type_id).constants if c.name == name)


def _time_s(timestamp) -> float | None:
    """uavcan.Timestamp to s; 0 (Timestamp.UNKNOWN) gives None."""
    return timestamp.usec * 1e-6 if timestamp.usec else None


#: Who may send what the controller acts on (bench/canbus/ids.py).
SOURCES: dict[int, frozenset[int]] = {
    DataTypeId.AHRS_SOLUTION: frozenset({NodeId.AHRS}),
    DataTypeId.STATIC_PRESSURE: frozenset({NodeId.DEPTH}),
    DataTypeId.PILOT_SETPOINT: frozenset({NodeId.PILOT}),
}


#: What the controller says it is (uavcan.protocol.GetNodeInfo.name).
NODE_NAME = "udrobot-controller"


def node_info(health: int):
    """The GetNodeInfo response: name, software version (the bench package's major.minor), status."""
    response = dronecan.uavcan.protocol.GetNodeInfo.Response()
    response.name = NODE_NAME
    major, minor = (int(part) for part in (__version__.split(".") + ["0"])[:2])
    response.software_version.major, response.software_version.minor = major, minor
    response.status.health = health
    response.status.mode = MODE_OPERATIONAL
    return response


class ControllerNode:
    """A :class:`Controller` on a :class:`bench.canbus.node.Node`: transfers in, messages out."""

    #: Received transfers between two looks at the kernel's drop count (about a simulated second).
    OVERLOAD_CHECK_EVERY = 400

    def __init__(self, node: Node, controller: Controller):
        self.node = node
        self.controller = controller
        config = controller.config
        self._gripper_close = _constant(DataTypeId.PILOT_SETPOINT, "GRIPPER_CLOSE")
        self._status = RateClock(config.status_rate_hz)
        self._node_status = NodeStatusClock(node, period_s=ids.NODE_STATUS_PERIOD_S)
        self._gripper = OnChange(repeat_s=ids.HARDPOINT_REPEAT_S)
        self._gripper_state: tuple | None = None
        self._answered_s: float | None = None
        self._drops = 0                                                  # kernel drops already reported
        self.foreign: collections.Counter[int] = collections.Counter()   # transfers ignored, by source
        self.handlers: dict[int, Callable[[Transfer], None]] = {
            DataTypeId.PILOT_SETPOINT: self._on_setpoint,
            DataTypeId.STATIC_PRESSURE: self._on_pressure,
            DataTypeId.AHRS_SOLUTION: self._on_ahrs,
            DataTypeId.ESC_STATUS: self._on_esc_status,
            DataTypeId.NODE_STATUS: self._on_node_status,
            DataTypeId.HARDPOINT_STATUS: self._on_hardpoint_status,
        }

    def handle(self, transfer: Transfer) -> None:
        """Dispatch one received transfer by data type id (others are ignored); answer
        uavcan.protocol.GetNodeInfo requests addressed to this node.

        Sensor data and setpoints count only from the node that owns them (``SOURCES``):
        a stray or rogue node cannot steer the robot; it is counted and logged once."""
        if transfer.request is not None:
            if transfer.request and transfer.data_type_id == ids.ServiceTypeId.GET_NODE_INFO \
                    and transfer.dest_node_id == self.node.node_id:
                self.node.respond(transfer, node_info(int(self.controller.health)))
            return
        handler = self.handlers.get(transfer.data_type_id)
        if handler is None:
            return
        owners = SOURCES.get(transfer.data_type_id)
        if owners is not None and transfer.source_node_id not in owners:
            self.foreign[transfer.source_node_id] += 1
            if self.foreign[transfer.source_node_id] == 1:
                log.warning("ignoring %s from node %d (expected node %s)", transfer.type_name,
                            transfer.source_node_id, "/".join(str(int(n)) for n in owners))
            return
        handler(transfer)

    def run(self, stopped: Callable[[], bool], poll_s: float = 0.02, announce_s: float = 0.5) -> None:
        """Receive and handle transfers until ``stopped()`` (checked every ``poll_s`` s of I/O wait),
        announcing the node until the simulation starts (see the module doc)."""
        next_announce, heard, received = 0.0, False, 0
        while not stopped():
            if not heard and time.monotonic() >= next_announce:
                self.announce()
                next_announce = time.monotonic() + announce_s
            transfer = self.node.receive(poll_s)
            if transfer is not None:
                # the simulation (or the robot) has started: a sample or a setpoint, not just other nodes
                # (real ESCs) talking before the bench
                heard = heard or transfer.data_type_id in SOURCES
                self.handle(transfer)
                received += 1
                if received % self.OVERLOAD_CHECK_EVERY == 0:
                    self.check_overload()
        self.check_overload()

    def check_overload(self) -> None:
        """Log the datagrams the kernel dropped on this node's socket, if more than last time."""
        drops = kernel_drops(self.node.bus) or 0
        if drops > self._drops:
            log.warning("overload: the kernel dropped %d datagrams on this node's socket so far (receive buffer "
                        "of %s bytes full); samples may be lost", drops, receive_buffer_bytes(self.node.bus))
            self._drops = drops

    def announce(self) -> None:
        """NodeStatus before any other node spoke, as DroneCAN nodes do when they start: uptime 0,
        MODE_INITIALIZATION.  Always transfer id 0 (a repeat of the same announcement), so that
        how many went out before the bench started changes none of the frames that follow."""
        status = codec.message(DataTypeId.NODE_STATUS, uptime_sec=0, health=int(self.controller.health),
                               mode=MODE_INITIALIZATION)
        self.node.publish(status, priority=ids.PRIORITY_LOW, transfer_id=0)

    # ------------------------------------------------------------------ handlers
    def _on_setpoint(self, transfer: Transfer) -> None:
        m = transfer.payload
        setpoint = Setpoint(_time_s(m.timestamp), m.depth, m.roll, m.pitch, m.yaw,
                            gripper_close=m.gripper == self._gripper_close, armed=bool(m.armed))
        command = self.controller.on_setpoint(setpoint)
        if command is not None:                  # failsafe: a zero command per setpoint
            self._publish(command)

    def _on_pressure(self, transfer: Transfer) -> None:
        self.controller.on_pressure(transfer.payload.static_pressure)

    def _on_ahrs(self, transfer: Transfer) -> None:
        m = transfer.payload
        # The sample time drives every filter.  0 is Timestamp.UNKNOWN in DroneCAN but
        # also the first instant of a simulation, so it is read as t = 0 s here.
        t = m.timestamp.usec * 1e-6
        command = self.controller.on_ahrs(t, codec.values(m.orientation_xyzw), codec.values(m.angular_velocity),
                                          codec.values(m.linear_acceleration))
        self._publish(command)

    def _on_esc_status(self, transfer: Transfer) -> None:
        self.controller.on_esc_status(transfer.payload.esc_index, transfer.payload.error_count)

    def _on_node_status(self, transfer: Transfer) -> None:
        self.controller.on_node_status(transfer.source_node_id, transfer.payload.health)

    def _on_hardpoint_status(self, transfer: Transfer) -> None:
        m = transfer.payload
        state = (m.hardpoint_id, m.status)
        if state != self._gripper_state:
            log.info("gripper (hardpoint %d): status %d, payload weight %.2f N",
                     m.hardpoint_id, m.status, m.payload_weight)
            self._gripper_state = state

    # ------------------------------------------------------------------ output
    def _publish(self, command: Command) -> None:
        """The messages of one sample, RawCommand last (nothing may follow it); nothing
        for an instant already answered."""
        t = command.time_s
        if t == self._answered_s:
            return
        self._answered_s = t
        setpoint = self.controller.setpoint
        request = None if setpoint is None else setpoint.gripper_close
        if self._gripper.due(t, request):
            self.node.publish(codec.message(DataTypeId.HARDPOINT_COMMAND, hardpoint_id=ids.GRIPPER_HARDPOINT_ID,
                                            command=GRIPPER_COMMANDS[request]), priority=ids.PRIORITY_MEDIUM)
        if self._status.due(t):
            self.node.publish(codec.message(
                DataTypeId.CONTROLLER_STATUS, timestamp={"usec": round(t * 1e6)},
                wrench=[float(v) for v in command.wrench], thrust=[float(v) for v in command.thrust],
                saturation=int(command.saturation), mode=int(command.mode)), priority=ids.PRIORITY_MEDIUM)
        if self._node_status.due(t):
            self._node_status.tick(t, int(self.controller.health), MODE_OPERATIONAL)
        self.node.publish(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=list(command.raw)), priority=ids.PRIORITY_HIGH)


# ---------------------------------------------------------------------- process
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="udrobot-controller",
        description="UDrobot controller (decoupled acceleration-feedback control, Cely et al. Section 4) "
                    "on a DroneCAN bus.",
    )
    parser.add_argument("--bus", help="bus spec, e.g. 'udp_multicast:[ff11::1]:43000' (always hop_limit=0) "
                                      "or 'socketcan:vcan0'")
    parser.add_argument("--config", help="TOML file with a [controller] section")
    parser.add_argument("--node-id", type=int, help=f"own node id (default {int(ids.NodeId.CONTROLLER)})")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a configuration key, e.g. depth.zeta=0.6 or model.Z_wdot=5 (repeatable)")
    parser.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"])
    return parser.parse_args(argv)


def configure(args: argparse.Namespace) -> tuple[ControllerConfig, BusSpec]:
    """Configuration and bus spec from the options; ConfigError/ValueError on bad input."""
    overrides = list(args.set)
    if args.bus is not None:
        overrides.append(f"bus={toml_value(args.bus)}")
    if args.node_id is not None:
        overrides.append(f"node_id={args.node_id}")
    config = load_config(args.config, overrides)
    if not config.bus:
        raise ConfigError("no bus given: use --bus SPEC or bus = \"...\" in the [controller] section of --config")
    try:
        spec = BusSpec.parse(config.bus)
    except ValueError as exc:
        raise ConfigError(f"bus {config.bus!r}: {exc}") from None
    return config, spec


def _log_receive_errors(node: Node) -> None:
    """The node's receive error counts and kernel drops, one line (nothing if all are zero)."""
    counts = {kind: n for kind, n in sorted(node.errors.items()) if n}
    drops = kernel_drops(node.bus)
    if drops:
        counts["kernel_drops"] = drops
    if counts:
        log.warning("receive errors: %s", ", ".join(f"{kind}={n}" for kind, n in counts.items()))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: 0 after SIGTERM/SIGINT, 2 for bad options or configuration, 1 if the bus fails."""
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(name)s %(levelname)s: %(message)s")
    try:
        config, spec = configure(args)
        controller = Controller(config)
    except (ConfigError, ValueError) as exc:
        print(f"udrobot-controller: error: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for signum in (signal.SIGTERM, signal.SIGINT):
        signal.signal(signum, lambda *_: stop.set())
    try:
        bus = open_bus(spec)
    except (can.CanError, OSError, ValueError) as exc:
        print(f"udrobot-controller: error: cannot open bus {spec}: {exc}", file=sys.stderr)
        return 1
    with Node(bus, config.node_id) as node:
        log.info("node %d on %s; receive buffer %s bytes; gains %s; designs %s", config.node_id, spec,
                 receive_buffer_bytes(bus),
                 {axis: {k: round(v, 4) for k, v in vars(g).items()} for axis, g in controller.gains.items()},
                 {axis: vars(d) for axis, d in config.axes.items()})
        try:
            ControllerNode(node, controller).run(stop.is_set)
        except can.CanError as exc:
            log.error("bus failure: %s", exc)
            return 1
        finally:
            _log_receive_errors(node)
    log.info("stopped")
    return 0
