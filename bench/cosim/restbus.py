"""The restbus: every node of the robot except the controller, emulated on simulated time.

A list of device nodes (:mod:`bench.devices`), built from the set of node ids
to emulate (:func:`build_nodes`; a node left out is real hardware on the bus,
and the port claims only the ids of the nodes in the list), and a dispatch map
{data type id -> nodes that accept it}.  Each step the master calls
:meth:`Restbus.publish` (the sensors take y(t_k); every node's samples, then
every node's status traffic), :meth:`Restbus.step` for the ESC and gripper
physics while the controller computes, and :meth:`Restbus.handle` for what
arrives (see :mod:`bench.cosim.master`).  Faults reach the nodes through their
typed hooks (:mod:`bench.cosim.injector`, :meth:`Restbus.node`).
"""
from __future__ import annotations

from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from ..canbus import codec, ids
from ..devices.base import Device
from ..devices.esc import EscModel, RealEsc
from ..devices.gripper import GripperModel
from ..devices.pilot_station import PilotStation
from ..devices.sensors import DepthSensorModel, ImuAhrsModel
from ..params import RobotParameters
from ..pool.sensing import attach as attach_pool
from ..scenario.loader import Scenario

D = ids.DataTypeId
SETPOINT_RATE_HZ = 10.0      # pilot station
ESC_STATUS_RATE_HZ = 10.0    # esc.Status of each ESC (DroneCAN ESCs report at 10-50 Hz)


class ControllerView:
    """What the bench saw of the controller, for the telemetry: its last esc.RawCommand and
    the saturation and mode of its last udrobot.ControllerStatus."""

    accepts = frozenset({D.ESC_RAW_COMMAND, D.CONTROLLER_STATUS})

    def __init__(self) -> None:
        self.raw_command = [0, 0, 0, 0]
        self.commands_received = 0
        self.saturation = 0
        self.mode = 0

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        if transfer.data_type_id == D.ESC_RAW_COMMAND:
            cmd = codec.values(transfer.payload.cmd)
            self.raw_command = cmd[:4] + [0] * max(0, 4 - len(cmd))
            self.commands_received += 1
        else:
            self.saturation = int(transfer.payload.saturation)
            self.mode = int(transfer.payload.mode)
        return True


def _sensor_parameters(scenario: Scenario, robot: RobotParameters) -> dict[str, float]:
    sensors = dict(robot.values("sensors"))
    for key in ("gyro_noise_density", "accel_noise_density", "attitude_noise", "depth_noise"):
        sensors[key] *= scenario.sensors.noise_scale
    return sensors


def _pool(sensor, scenario: Scenario, robot: RobotParameters):
    """``sensor`` with the scenario's [pool.ahrs], [pool.depth_sensor], [pool.latency] that are on."""
    plant = {**robot.values("plant"), **scenario.plant}
    return attach_pool(sensor, scenario.pool, scenario.info.seed, scenario.info.step_s, plant)


def _ahrs(scenario, robot, rng) -> ImuAhrsModel:
    ahrs = ImuAhrsModel(_sensor_parameters(scenario, robot), rng, scenario.sensors.ahrs_rate_hz)
    ahrs.gyro_bias = ahrs.gyro_bias + np.asarray(scenario.sensors.gyro_bias_radps)
    return _pool(ahrs, scenario, robot)


#: How each emulated node is made from (scenario, robot parameters, the run's generator).
BUILDERS: dict[ids.NodeId, Callable[[Scenario, RobotParameters, np.random.Generator], Device]] = {
    ids.NodeId.PILOT: lambda s, robot, rng: PilotStation(SETPOINT_RATE_HZ),
    ids.NodeId.DEPTH: lambda s, robot, rng: _pool(DepthSensorModel(_sensor_parameters(s, robot), rng,
                                                                   s.sensors.depth_rate_hz), s, robot),
    ids.NodeId.AHRS: _ahrs,
    **{node: (lambda s, robot, rng, i=i: EscModel(i, robot.values("esc"), status_rate_hz=ESC_STATUS_RATE_HZ))
       for i, node in enumerate(ids.ESC_NODES)},
    ids.NodeId.GRIPPER: lambda s, robot, rng: GripperModel(robot.values("gripper")),
}


def build_nodes(scenario: Scenario, robot: RobotParameters, rng: np.random.Generator,
                emulate: Iterable[ids.NodeId] = ids.BENCH_NODES) -> list[Device]:
    """The emulated nodes, in the order they publish (``ids.BENCH_NODES``)."""
    wanted = frozenset(emulate)
    return [BUILDERS[node](scenario, robot, rng) for node in ids.BENCH_NODES if node in wanted]


class Restbus:
    """The emulated nodes of the bench (see the module docstring).

    The pilot station, the AHRS, the depth sensor and the gripper are always emulated
    (the bench needs them to fly the procedure); any ESC may be real, and then its rotor
    speed comes from its esc.Status (:class:`RealEsc`).
    """

    def __init__(self, nodes: Sequence[Device], port, plant: Mapping[str, float]):
        self.port = port
        self.nodes = list(nodes)
        self._by_id = {node.node_id: node for node in self.nodes}
        self.pilot_station: PilotStation = self._by_id[ids.NodeId.PILOT]
        self.ahrs: ImuAhrsModel = self._by_id[ids.NodeId.AHRS]
        self.depth: DepthSensorModel = self._by_id[ids.NodeId.DEPTH]
        self.gripper: GripperModel = self._by_id[ids.NodeId.GRIPPER]
        self.rotors = [self._by_id.get(node) or RealEsc(i) for i, node in enumerate(ids.ESC_NODES)]
        self.controller = ControllerView()
        self.dispatch: dict[int, list] = {}
        for handler in (self.controller, *self.nodes, *(r for r in self.rotors if isinstance(r, RealEsc))):
            for dtid in handler.accepts:
                self.dispatch.setdefault(dtid, []).append(handler)
        self._sampling = [n for n in self.nodes if type(n).samples is not Device.samples]
        self._sensing = [n for n in self.nodes if type(n).sense is not Device.sense]
        self._stepping = [n for n in self.nodes if type(n).step is not Device.step and n not in self.rotors]
        self._pressure_to_depth = (plant["p_atm"], plant["rho"] * plant["g"])
        self.real_escs = [r for r in self.rotors if isinstance(r, RealEsc)]
        self.rpm = [0.0] * len(self.rotors)
        self.samples_sent = 0

    @property
    def node_ids(self) -> list[ids.NodeId]:
        return [node.node_id for node in self.nodes]

    def node(self, node_id: ids.NodeId) -> Device | None:
        """The emulated node ``node_id`` (None: not emulated, real hardware in its place)."""
        return self._by_id.get(node_id)

    # ------------------------------------------------------------------ publishing
    def publish(self, t: float, y, sp) -> int:
        """Everything due at ``t``; returns 1 if an AHRS sample went out intact (the controller will answer).

        What the controller's answer depends on goes first (every node's :meth:`samples`):
        the pilot setpoint, the depth sample, and the AHRS sample, which the controller
        answers at once.  The status traffic of the ESCs, the gripper and the pilot station
        follows while it computes; the controller reads it after its answer and uses it at
        the next sample, as an autopilot uses the latest telemetry it has when its control
        loop runs.
        """
        pub = self.port.publish
        self.pilot_station.setpoint = sp
        for node in self._sensing:
            node.rotor_rpm = self.rpm            # over [t_k-1, t_k]: what vibrates the sensors at t_k
            node.sense(y)
        sampled = 0
        for node in self._sampling:
            for out in node.samples(t):
                intact = pub(node.node_id, out.payload, out.priority)
                if node is self.ahrs and out.priority == ids.PRIORITY_HIGH:      # the sample, not its NodeStatus
                    self.samples_sent += intact
                    sampled = int(intact)
        for node in self.nodes:
            for out in node.messages(t):
                pub(node.node_id, out.payload, out.priority)
        return sampled

    # ------------------------------------------------------------------ receiving
    def handle(self, transfer: codec.Transfer, t: float) -> None:
        """Hand a transfer from the bus to the nodes that accept its data type."""
        for handler in self.dispatch.get(transfer.data_type_id, ()):
            handler.handle(transfer, t)

    # ------------------------------------------------------------------ physics
    def step(self, t: float, h: float) -> list[float]:
        """Rotor speeds (rpm) to apply over [t, t + h]; the other nodes' physics over it too."""
        self.rpm = rpm = [rotor.step(t, h) for rotor in self.rotors]
        for node in self._stepping:
            node.step(t, h)
        return rpm

    # ------------------------------------------------------------------ telemetry
    @property
    def esc_telemetry(self) -> list[float]:
        """Voltage (V), current (A), temperature (K) and error_count of ESC 1, then ESC 2... (real or emulated)."""
        return [value for rotor in self.rotors for value in rotor.telemetry]

    @property
    def sensor_depth_m(self) -> float:
        """The depth the last depth sample says (m): (p - p_atm) / (rho g)."""
        p_atm, rho_g = self._pressure_to_depth
        return (self.depth.reading_Pa - p_atm) / rho_g

    def counters(self) -> dict:
        return {"frames_sent": self.port.frames_sent, "frames_received": self.port.frames_received,
                "samples_sent": self.samples_sent, "commands_received": self.controller.commands_received,
                "receive_errors": dict(self.port.errors)}
