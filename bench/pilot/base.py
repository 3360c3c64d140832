"""What a pilot is to the master: the view it gets each step, the setpoint it returns, the :class:`Pilot` protocol.

The master (:mod:`bench.cosim.master`) builds a :class:`View` from the plant outputs y(t_k)
once per step, calls ``pilot.update(view)`` and hands the :class:`Setpoint` to the pilot
station (:mod:`bench.devices.pilot_station`); the telemetry records ``stage`` and
``try_number`` every step, the summary ``tries_at_capture``, and a scenario with
``[scenario].end_when_done_s`` ends on ``finished_at_s``.
"""
from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable


class Setpoint(NamedTuple):
    """What the pilot station sends (udrobot.PilotSetpoint)."""

    depth_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    gripper_close: bool
    armed: bool = True


class View(NamedTuple):
    """What the pilot sees at time t (made once per step: a named tuple, cheap to build)."""

    t: float
    x_m: float
    y_m: float
    depth_m: float
    yaw_rad: float
    roll_rad: float
    pitch_rad: float
    gripper_x_m: float          # where the camera shows the gripper
    gripper_y_m: float
    gripper_pos: float          # 0 open .. 1 closed
    holding: bool               # the object is in the gripper
@runtime_checkable
class Pilot(Protocol):
    """What the master calls of any pilot (the scripted grasp procedure, a reference profile)."""

    stage: int                      # the procedure's stage (Section 5.1), 0..4, for the telemetry
    try_number: int                 # the grasp try under way (0: none yet)
    tries_at_capture: int           # the tries it took to catch the object (0: not caught)

    @property
    def finished_at_s(self) -> float | None:
        """When the procedure was over (s of simulated time), None until then."""

    def update(self, view: View) -> Setpoint:
        """The setpoint for the step whose plant outputs ``view`` shows (called once per step)."""
