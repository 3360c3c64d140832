"""The telemetry columns of a recorded run: each message kind held (zero-order) at the AHRS sample times.

The column names and meanings are telemetry.csv's (:mod:`bench.telemetry.columns`), decoded as the bench's
recorder decodes what it sent: ``sensor_depth_m`` = (p - p_atm) / (rho g) of the last StaticPressure
(:attr:`bench.cosim.restbus.Restbus.sensor_depth_m`), the AHRS columns from the last ahrs.Solution,
``gripper_cmd`` from the last udrobot.PilotSetpoint, ``cmd1-4`` from the last
esc.RawCommand, the ESC columns from each ESC's last esc.Status (``rpm`` what the ESC reports),
``gripper_pos`` the last hardpoint.Status (1 closed, 0 otherwise: the status says no more),
``payload_attached`` whether it reports a payload weight, ``saturation`` and ``controller_mode`` from the
last udrobot.ControllerStatus.  Before a kind's first message its columns are nan.

The references are the pilot's, which move between the pilot station's messages (10 Hz; the stick's ramp,
the tilts' smoothing): telemetry.csv records them at every step, a log at each message.  They are
interpolated linearly between consecutive setpoints (held across a gap of more than
:data:`SETPOINT_GAP_PERIODS` periods): on the bench's own runs this gives its RMS errors within 0.1 %,
the last setpoint held gives them within 4 %.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from ..canbus import ids
from .run import Series


#: Setpoints further apart than this many median periods are not interpolated between (the last one is held).
SETPOINT_GAP_PERIODS = 3.0


def interpolated(series: Series, t: np.ndarray, name: str, *, angle: bool = False) -> np.ndarray:
    """The field ``name`` linearly interpolated between consecutive messages at the times ``t`` (s), held where
    they are more than :data:`SETPOINT_GAP_PERIODS` apart and after the last one; nan before the first.
    ``angle``: interpolated on the unwrapped angle (rad)."""
    out = held(series, t, name)
    if len(series) < 2:
        return out
    ts, values = series.time_s, series[name]
    if angle:
        values = np.unwrap(values)
    k = np.searchsorted(ts, t + 1e-9, side="right") - 1
    span = np.diff(ts)
    inside = (k >= 0) & (k < len(ts) - 1)
    ok = np.zeros(len(t), bool)
    ok[inside] = span[k[inside]] <= SETPOINT_GAP_PERIODS * float(np.median(span))
    out[ok] = np.interp(t[ok], ts, values)
    return out


def held(series: Series, t: np.ndarray, name: str) -> np.ndarray:
    """The field ``name`` of the latest message at or before each time of ``t`` (s); nan before the first."""
    k = np.searchsorted(series.time_s, t + 1e-9, side="right") - 1
    values = series[name]
    out = np.full(len(t), np.nan)
    ok = k >= 0
    out[ok] = values[k[ok]]
    return out


def telemetry_columns(series: Mapping[str, Series], plant: Mapping[str, float]) -> dict[str, np.ndarray]:
    """The columns a log gives (but ``stage``, ``try``), on the AHRS sample times."""
    ahrs = series["ahrs"]
    t = ahrs.time_s
    out: dict[str, np.ndarray] = {"time_s": t}
    names = ("ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_p_radps", "gyro_q_radps", "gyro_r_radps",
             "acc_x_mps2", "acc_y_mps2", "acc_z_mps2")
    for column, field in zip(names, ahrs.fields):
        out[column] = np.asarray(ahrs[field], dtype=float)
    rho_g = plant["rho"] * plant["g"]
    out["sensor_depth_m"] = (held(series["depth"], t, "pressure_Pa") - plant["p_atm"]) / rho_g
    setpoint = series["setpoint"]
    for column, field in (("ref_depth_m", "depth_m"), ("ref_roll_rad", "roll_rad"), ("ref_pitch_rad", "pitch_rad"),
                          ("ref_yaw_rad", "yaw_rad")):
        out[column] = interpolated(setpoint, t, field, angle=field == "yaw_rad")
    out["gripper_cmd"] = held(setpoint, t, "gripper")
    for i in range(1, 5):
        out[f"cmd{i}"] = held(series["command"], t, f"cmd{i}")
        esc = series[f"esc{i}"]
        out[f"rpm{i}"] = held(esc, t, "rpm")
        for what in ("voltage_V", "current_A", "temperature_K", "error_count"):
            out[f"esc{i}_{what}"] = held(esc, t, what)
    gripper = _own_hardpoint(series["gripper"])
    status = held(gripper, t, "status")
    out["gripper_pos"] = np.where(np.isnan(status), np.nan, (status >= ids.GRIPPER_GRIP).astype(float))
    weight = held(gripper, t, "payload_weight_N")
    out["payload_attached"] = np.where(np.isnan(weight), 0.0, (weight > 0).astype(float))
    out["saturation"] = held(series["controller_status"], t, "saturation")
    out["controller_mode"] = held(series["controller_status"], t, "mode")
    return out


def _own_hardpoint(series: Series) -> Series:
    """The gripper's hardpoint.Status only (hardpoint ``ids.GRIPPER_HARDPOINT_ID``)."""
    keep = series["hardpoint_id"] == ids.GRIPPER_HARDPOINT_ID
    return Series(series.time_s[keep], {name: values[keep] for name, values in series.fields.items()})
