"""The steady traffic of a run on its bus, for its bus load (:mod:`bench.canbus.load`).

Not a table of rates: :func:`traffic` drives the run's own restbus (:class:`Restbus`,
built from the scenario as a run builds it) for :data:`bench.canbus.load.DRY_RUN_S` of
simulated time and encodes every transfer as the bus carries it (classic 8-byte frames
or CAN FD).  The controller's side is its contract, as the lockstep counts it
(:class:`bench.cosim.lockstep.ControllerAnswers`: one esc.RawCommand per sample, cmd[0..3]),
with the other messages the shipped controller sends with each answer at the cadence
``bench.canbus.ids`` gives them (udrobot.ControllerStatus, hardpoint.Command, NodeStatus;
docs/controller.md, "It writes").  The bench imports nothing of the controller: it is the
unit under test.  A real ESC's esc.Status is counted at :data:`REAL_ESC_STATUS_HZ` (the
top of the 10-50 Hz that DroneCAN ESCs publish) instead of the emulated ESC's rate.
"""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .. import params as robot_params
from ..canbus import codec, ids
from ..canbus.clock import RateClock
from ..canbus.load import DRY_RUN_S, Load, Stream, bus_load
from ..fmu import INDEX
from .lockstep import ControllerAnswers
from .restbus import ESC_STATUS_RATE_HZ, Restbus, build_nodes

D = ids.DataTypeId
#: esc.Status of a real ESC (Hz): the top of what DroneCAN ESCs publish.
REAL_ESC_STATUS_HZ = 50.0


class _Recorder:
    """What a port or a node sends, encoded for the bus, by (node, data type)."""

    def __init__(self, fd: bool, scale: dict[int, float]):
        self.fd, self.scale = fd, scale
        self.streams: dict[tuple[int, int], Stream] = {}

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
    """The port a dry-run restbus publishes through: every transfer recorded, and counted for the contract."""

    def __init__(self, fd: bool, scale: dict[int, float], answers: ControllerAnswers):
        super().__init__(fd, scale)
        self.answers = answers

    def publish(self, node_id: int, payload, priority: int) -> bool:
        self.record(node_id, payload, priority)
        stamp = getattr(payload, "timestamp", None)
        if stamp is not None:
            self.answers.arrived(codec.get_dronecan_data_type(payload).default_dtid, stamp.usec * 1e-6)
        return True


class _Controller:
    """What a controller meeting the contract sends for each answer owed, in the shipped controller's order."""

    def __init__(self, recorder: _Recorder):
        self.recorder = recorder
        self.status = RateClock(ids.CONTROLLER_STATUS_RATE_HZ)
        self.hardpoint = RateClock.every(ids.HARDPOINT_REPEAT_S)
        self.node_status = RateClock.every(ids.NODE_STATUS_PERIOD_S)

    def answer(self, t: float) -> None:
        send = self.recorder.record
        if self.hardpoint.due(t):
            send(ids.NodeId.CONTROLLER, codec.message(D.HARDPOINT_COMMAND, hardpoint_id=ids.GRIPPER_HARDPOINT_ID,
                                                      command=ids.GRIPPER_RELEASE), ids.PRIORITY_MEDIUM)
        if self.status.due(t):
            send(ids.NodeId.CONTROLLER, codec.message(D.CONTROLLER_STATUS, timestamp={"usec": round(t * 1e6)},
                                                      wrench=[0.0] * 4, thrust=[0.0] * 4), ids.PRIORITY_MEDIUM)
        if self.node_status.due(t):
            send(ids.NodeId.CONTROLLER, codec.message(D.NODE_STATUS, uptime_sec=int(t)), ids.PRIORITY_LOW)
        send(ids.NodeId.CONTROLLER, codec.message(D.ESC_RAW_COMMAND, cmd=[0] * len(ids.ESC_NODES)), ids.PRIORITY_HIGH)


class _Setpoint:
    depth_m, roll_rad, pitch_rad, yaw_rad, gripper_close, armed = 0.5, 0.0, 0.0, 0.0, False, True


def traffic(scenario, *, fd: bool, real_esc: Iterable[int] = ()) -> list[Stream]:
    """The steady traffic of a run of ``scenario`` (see the module docstring); ``real_esc``: esc_index of
    the real ESCs, whose esc.Status is counted at :data:`REAL_ESC_STATUS_HZ`."""
    robot = robot_params.load()
    plant = {**robot.values("plant"), **scenario.plant}
    scale = {int(ids.ESC_NODES[i]): REAL_ESC_STATUS_HZ / ESC_STATUS_RATE_HZ for i in real_esc}
    answers = ControllerAnswers(scenario.run.sensor_timeout_s)
    side = _RestbusSide(fd, scale, answers)
    restbus = Restbus(build_nodes(scenario, robot, np.random.default_rng(0)), side, plant)
    controller = _Controller(side)
    y = np.zeros(len(INDEX))
    y[INDEX["pressure"]] = plant["p_atm"]
    h = scenario.info.step_s
    for k in range(int(round(DRY_RUN_S / h))):
        restbus.publish(k * h, y, _Setpoint)
        for _ in range(answers.take()):
            controller.answer(k * h)
    return sorted(side.streams.values(), key=lambda s: (s.node_id, s.type_name))


def run_load(scenario, spec, real_esc: bool | Iterable[int] = False) -> Load:
    """The load of a run of ``scenario`` on the bus of ``spec`` (a :class:`bench.canbus.bus.BusSpec`);
    ``real_esc``: True (all four) or the thruster numbers (1-4) of the real ESCs."""
    thrusters = range(1, len(ids.ESC_NODES) + 1) if real_esc is True else (real_esc or ())
    return bus_load(traffic(scenario, fd=spec.carries_fd, real_esc=[n - 1 for n in thrusters]), spec)
