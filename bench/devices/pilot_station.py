"""The pilot station node: sends the pilot's references (udrobot.PilotSetpoint) at 10 Hz.

The scripted pilot (:mod:`bench.pilot.scripted`) decides the references; this node
puts them on the bus: at ``rate_hz`` and at once when the gripper request
changes, in the first pass of a step (the controller's answer depends on them).
"""
from __future__ import annotations

from bench.canbus import codec, ids
from bench.canbus.clock import RateClock
from bench.devices.base import Device, Outgoing


class PilotStation(Device):
    """Node ``ids.NodeId.PILOT``; set :attr:`setpoint` (anything with depth_m, roll_rad, pitch_rad,
    yaw_rad, gripper_close, armed) before :meth:`samples`."""

    def __init__(self, rate_hz: float = 10.0) -> None:
        super().__init__(ids.NodeId.PILOT)
        self.setpoint = None
        self._clock = RateClock(rate_hz)
        self._gripper_request: bool | None = None

    def samples(self, t: float) -> list[Outgoing]:
        sp = self.setpoint
        if not (self._clock.due(t) or sp.gripper_close != self._gripper_request):
            return []
        self._gripper_request = sp.gripper_close
        return [Outgoing(codec.message(
            ids.DataTypeId.PILOT_SETPOINT, timestamp={"usec": int(round(t * 1e6))}, depth=sp.depth_m,
            roll=sp.roll_rad, pitch=sp.pitch_rad, yaw=sp.yaw_rad, gripper=int(sp.gripper_close), armed=sp.armed),
            ids.PRIORITY_MEDIUM)]
