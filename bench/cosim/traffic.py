"""The steady traffic of a run on its bus, for its bus load (:mod:`bench.canbus.load`).

Not a table of rates: :func:`traffic` drives the run's own restbus (:class:`Restbus`,
built from the scenario as a run builds it) and the shipped controller's node
(:class:`bench.controller.app.ControllerNode`, fed what the restbus sends) for
:data:`bench.canbus.load.DRY_RUN_S` of simulated time, and encodes every transfer as
the bus carries it (classic 8-byte frames or CAN FD).  The controller's side is its
contract (one esc.RawCommand per ahrs.Solution) and the shipped controller's slower
messages; a real ESC's esc.Status is counted at :data:`REAL_ESC_STATUS_HZ` (the top of
the 10-50 Hz that DroneCAN ESCs publish) instead of the emulated ESC's rate.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .. import params as robot_params
from ..canbus import codec, ids
from ..canbus.load import DRY_RUN_S, Load, Stream, bus_load
from ..controller.app import ControllerNode
from ..controller.config import load_config
from ..controller.core import Controller
from ..fmu import INDEX
from .restbus import ESC_STATUS_RATE_HZ, Restbus, build_nodes

#: esc.Status of a real ESC (Hz): the top of what DroneCAN ESCs publish.
REAL_ESC_STATUS_HZ = 50.0


class _Recorder:
    """What a port or a node sends, encoded for the bus, by (node, data type)."""

    def __init__(self, fd: bool, scale: dict[int, float]):
        self.fd, self.scale = fd, scale
        self.streams: dict[tuple[int, int], Stream] = {}
        self.inbox: list[codec.Transfer] = []

    def record(self, node_id: int, payload, priority: int) -> None:
        dtid = codec.get_dronecan_data_type(payload).default_dtid
        key = (int(node_id), dtid)
        stream = self.streams.setdefault(key, Stream(int(node_id), codec.get_dronecan_data_type(payload).full_name))
        frames = codec.encode(payload, source_node_id=int(node_id), transfer_id=0, priority=priority, fd=self.fd)
        repeat = self.scale.get(int(node_id), 1.0) if dtid == ids.DataTypeId.ESC_STATUS else 1.0
        stream.transfers_per_s += repeat / DRY_RUN_S
        for _ in range(int(round(repeat))):
            stream.frames.extend((f.arbitration_id, bytes(f.data)) for f in frames)


class _RestbusSide(_Recorder):
    """The port a dry-run restbus publishes through: every transfer recorded and kept for the controller."""

    def publish(self, node_id: int, payload, priority: int) -> bool:
        self.record(node_id, payload, priority)
        self.inbox.append(codec.Transfer(codec.get_dronecan_data_type(payload).default_dtid, int(node_id), 0,
                                         priority, payload))
        return True


class _ControllerSide:
    """The bus node a dry-run ControllerNode publishes through."""

    def __init__(self, recorder: _Recorder):
        self.recorder, self.node_id, self.bus = recorder, int(ids.NodeId.CONTROLLER), None

    def publish(self, payload, *, priority: int = ids.PRIORITY_MEDIUM, transfer_id: int | None = None) -> None:
        self.recorder.record(self.node_id, payload, priority)

    def respond(self, request, payload) -> None:
        """Service answers (GetNodeInfo at start-up) are not steady traffic."""


class _Setpoint:
    depth_m, roll_rad, pitch_rad, yaw_rad, gripper_close, armed = 0.5, 0.0, 0.0, 0.0, False, True


def traffic(scenario, *, fd: bool, real_esc: Iterable[int] = ()) -> list[Stream]:
    """The steady traffic of a run of ``scenario`` (see the module docstring); ``real_esc``: esc_index of
    the real ESCs, whose esc.Status is counted at :data:`REAL_ESC_STATUS_HZ`."""
    robot = robot_params.load()
    plant = {**robot.values("plant"), **scenario.plant}
    scale = {int(ids.ESC_NODES[i]): REAL_ESC_STATUS_HZ / ESC_STATUS_RATE_HZ for i in real_esc}
    side = _RestbusSide(fd, scale)
    restbus = Restbus(build_nodes(scenario, robot, np.random.default_rng(0)), side, plant)
    controller = ControllerNode(_ControllerSide(side), Controller(load_config()))
    y = np.zeros(len(INDEX))
    y[INDEX["pressure"]] = plant["p_atm"]
    h = scenario.info.step_s
    for k in range(int(round(DRY_RUN_S / h))):
        restbus.publish(k * h, y, _Setpoint)
        inbox, side.inbox = side.inbox, []
        for transfer in inbox:
            controller.handle(transfer)
    return sorted(side.streams.values(), key=lambda s: (s.node_id, s.type_name))


def run_load(scenario, spec, real_esc: bool | Iterable[int] = False) -> Load:
    """The load of a run of ``scenario`` on the bus of ``spec`` (a :class:`bench.canbus.bus.BusSpec`);
    ``real_esc``: True (all four) or the thruster numbers (1-4) of the real ESCs."""
    thrusters = range(1, len(ids.ESC_NODES) + 1) if real_esc is True else (real_esc or ())
    return bus_load(traffic(scenario, fd=spec.carries_fd, real_esc=[n - 1 for n in thrusters]), spec)
