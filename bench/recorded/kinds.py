"""The message kinds a recorded run is made of: which role sends them, what fields they give.

Each :class:`Kind` turns a decoded payload (a record of :mod:`bench.canbus.compiled`, as the
reassembler gives it) into the values of its fields, decoded as the controller and the bench's
recorder decode them: the Euler angles of ahrs.Solution's quaternion (:mod:`bench.canbus.attitude`),
the raw static pressure (Pa; :mod:`bench.recorded.hold` makes it a depth as the recorder does).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from ..canbus import codec, ids
from ..canbus.attitude import euler_from_quaternion_xyzw

D = ids.DataTypeId


@dataclass(frozen=True)
class Kind:
    """A message kind: its data type, the roles that send it, its fields and how to read them.

    ``stamped``: the message carries its own uavcan.Timestamp (the sample's time on the sender's clock)."""

    name: str
    data_type_id: int
    roles: tuple[str, ...]
    fields: tuple[str, ...]
    read: Callable[[Any], tuple[float, ...]]
    stamped: bool = False


def _ahrs(p) -> tuple[float, ...]:
    try:
        euler = euler_from_quaternion_xyzw(codec.values(p.orientation_xyzw))
    except ValueError:                                 # a zero quaternion: no attitude in this sample
        euler = (math.nan,) * 3
    return (*euler, *codec.values(p.angular_velocity), *codec.values(p.linear_acceleration))


def _command(p) -> tuple[float, ...]:
    cmd = codec.values(p.cmd)[:4]
    return tuple(float(c) for c in cmd + [0] * (4 - len(cmd)))


def _esc(p) -> tuple[float, ...]:
    return (float(p.rpm), float(p.voltage), float(p.current), float(p.temperature), float(p.error_count),
            float(p.esc_index))


def _gripper(p) -> tuple[float, ...]:
    return float(p.status), float(p.payload_weight), float(p.hardpoint_id)


KINDS: tuple[Kind, ...] = (
    Kind("ahrs", D.AHRS_SOLUTION, ("ahrs",),
         ("roll_rad", "pitch_rad", "yaw_rad", "p_radps", "q_radps", "r_radps", "ax_mps2", "ay_mps2", "az_mps2"),
         _ahrs, stamped=True),
    Kind("depth", D.STATIC_PRESSURE, ("depth",), ("pressure_Pa",), lambda p: (float(p.static_pressure),)),
    Kind("setpoint", D.PILOT_SETPOINT, ("pilot",),
         ("depth_m", "roll_rad", "pitch_rad", "yaw_rad", "gripper", "armed"),
         lambda p: (float(p.depth), float(p.roll), float(p.pitch), float(p.yaw), float(p.gripper), float(p.armed)),
         stamped=True),
    Kind("command", D.ESC_RAW_COMMAND, ("controller",), ("cmd1", "cmd2", "cmd3", "cmd4"), _command),
    Kind("controller_status", D.CONTROLLER_STATUS, ("controller",), ("saturation", "mode"),
         lambda p: (float(p.saturation), float(p.mode))),
    Kind("gripper", D.HARDPOINT_STATUS, ("gripper",), ("status", "payload_weight_N", "hardpoint_id"), _gripper),
    *(Kind(f"esc{i}", D.ESC_STATUS, (f"esc{i}",),
           ("rpm", "voltage_V", "current_A", "temperature_K", "error_count", "esc_index"), _esc)
      for i in range(1, 5)),
)

#: Each kind by (data type id, role).
BY_TYPE_AND_ROLE: dict[tuple[int, str], Kind] = {(k.data_type_id, role): k for k in KINDS for role in k.roles}
