"""Emulated gripper control board: a one-DOF gripper that opens and closes in ``actuation_time``.

Commands: ``hardpoint.Command`` (hardpoint_id = ``ids.GRIPPER_HARDPOINT_ID``,
command 0 release, >= 1 grip, as the DSDL says) and, as ArduPilot drives servo
grippers, ``actuator.ArrayCommand`` (actuator_id = ``ids.GRIPPER_ACTUATOR_ID``,
command_value > 0.5 grips).  Reports ``hardpoint.Status`` with the weight it
holds.
"""
from __future__ import annotations

from typing import Mapping

from bench.canbus import codec, ids
from bench.canbus.clock import RateClock
from bench.devices.base import Device, Outgoing

#: Position at or beyond which the gripper counts as closed (1) or open (0).
_END_TOLERANCE = 1e-9


class GripperModel(Device):
    """Gripper position 0 (open) .. 1 (closed), moving at 1/actuation_time per second toward its target.

    Fault hooks: set :attr:`fail_to_close` to make closing commands do nothing;
    call :meth:`open_spontaneously` to make it let go.  The bench sets
    :attr:`held_weight_N` while a payload is in the gripper.
    """

    accepts = frozenset({ids.DataTypeId.HARDPOINT_COMMAND, ids.DataTypeId.ACTUATOR_ARRAY_COMMAND})

    def __init__(self, params: Mapping[str, float], *, status_rate_hz: float = 10.0) -> None:
        if "actuation_time" not in params or not params["actuation_time"] > 0:
            raise ValueError("GripperModel: [gripper] actuation_time (s) must be > 0, "
                             f"got {params.get('actuation_time')!r}")
        super().__init__(ids.NodeId.GRIPPER)
        self.actuation_time_s = float(params["actuation_time"])
        self.position = 0.0                  #: 0 open .. 1 closed
        self.target = 0.0
        self.held_weight_N = 0.0             #: weight of the held payload in water (N), set by the bench
        self.fail_to_close = False           #: fault: closing commands are ignored
        self._status = RateClock(status_rate_hz)

    # ------------------------------------------------------------------ commands
    def grip(self) -> None:
        if not self.fail_to_close:
            self.target = 1.0

    def release(self) -> None:
        self.target = 0.0

    def open_spontaneously(self) -> None:
        """Fault: the gripper opens by itself (as if the servo lost power)."""
        self.release()

    def _set(self, grip: bool) -> None:
        if grip:
            self.grip()
        else:
            self.release()

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        payload = transfer.payload
        if transfer.data_type_id == ids.DataTypeId.HARDPOINT_COMMAND:
            if payload.hardpoint_id != ids.GRIPPER_HARDPOINT_ID:
                return False
            self._set(payload.command >= ids.GRIPPER_GRIP)
            return True
        if transfer.data_type_id == ids.DataTypeId.ACTUATOR_ARRAY_COMMAND:
            mine = [c for c in payload.commands if c.actuator_id == ids.GRIPPER_ACTUATOR_ID]
            if not mine:
                return False
            self._set(mine[-1].command_value > 0.5)
            return True
        return False

    # ------------------------------------------------------------------ physics
    def step(self, t: float, h: float) -> None:
        travel = h / self.actuation_time_s
        if self.target > self.position:
            self.position = min(self.target, self.position + travel)
        else:
            self.position = max(self.target, self.position - travel)

    @property
    def closed(self) -> bool:
        return self.position >= 1.0 - _END_TOLERANCE

    @property
    def open(self) -> bool:
        return self.position <= _END_TOLERANCE

    @property
    def open_enough(self) -> bool:
        """The fingers have let go (a third of the way open)."""
        return self.position < 0.66

    # ------------------------------------------------------------------ outputs
    def status(self) -> codec.Record:
        """hardpoint.Status: status 1 (GRIP) once fully closed, else 0; the held weight (N)."""
        return codec.message(
            ids.DataTypeId.HARDPOINT_STATUS,
            hardpoint_id=ids.GRIPPER_HARDPOINT_ID,
            payload_weight=self.held_weight_N if self.closed else 0.0,
            payload_weight_variance=0.0,
            status=ids.GRIPPER_GRIP if self.closed else ids.GRIPPER_RELEASE,
        )

    def outputs(self, t: float) -> list[Outgoing]:
        return [Outgoing(self.status(), ids.PRIORITY_MEDIUM)] if self._status.due(t) else []
