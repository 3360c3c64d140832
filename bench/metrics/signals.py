"""What a tracking metric is computed on: the true state or the sensed one, and over which samples.

``signal = "true"`` (the default) uses the plant's state at t_k (the FMU outputs:
``depth_m``, ``roll_rad`` ...); ``signal = "sensed"`` uses what the robot's own sensors sent, as the
controller decodes it: the Euler angles of the last ahrs.Solution, and the depth of the body origin
from the last air_data.StaticPressure, corrected for the port's offset with the sensed attitude as the
controller does it (docs/controller.md).  The paper's Section 6 numbers are RMS errors of the robot's own
sensors: ``"sensed"``.

The window: the samples recorded in ``stages`` (default 1-4, Section 5.1; 0 is the pre-roll), and, with
``until_release_plus_s``, none later than that many seconds after the first release of the object (the
ball test ended about 20 s after its release; a run without a release counts to its end).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from bench.metrics.procedure import first_release_index, plant_values
from bench.metrics.registry import declare
from bench.telemetry.table import PROCEDURE, Telemetry

#: The values of a tracking metric's ``signal``.
SIGNALS = ("true", "sensed")

declare("signal", kind=str, choices=SIGNALS, describes=True, doc=(
    '"true": the plant state (FMU outputs); "sensed": what the sensors sent, as the controller decodes it '
    '(the paper\'s Section 6 numbers)'))
declare("stages", kind="list", minimum=0, maximum=4, integers=True, describes=True,
        doc="the stages whose samples count (0 pre-roll, 1-4 the procedure of Section 5.1)")
declare("until_release_plus_s", kind=float, unit="s", minimum=0.0, describes=True, doc=(
    "count no sample later than this after the first release (unset: to the end; no release: to the end)"))
declare("sensor_x", kind=float, unit="m", doc="depth sensor port in {b} (default [plant] of the scenario)")
declare("sensor_y", kind=float, unit="m", doc="depth sensor port in {b} (default [plant] of the scenario)")
declare("sensor_z", kind=float, unit="m", doc="depth sensor port in {b} (default [plant] of the scenario)")


def check_signal(signal: str) -> str:
    if signal not in SIGNALS:
        raise ValueError(f"signal {signal!r}: expected one of {', '.join(SIGNALS)}")
    return signal


def sensor_port(sensor_x: float | None = None, sensor_y: float | None = None,
                sensor_z: float | None = None) -> tuple[float, float, float]:
    """The depth sensor port r_s in {b} (m): udrobot.toml [plant] with the given overrides."""
    plant = plant_values(sensor_x=sensor_x, sensor_y=sensor_y, sensor_z=sensor_z)
    return plant["sensor_x"], plant["sensor_y"], plant["sensor_z"]


def sensed_depth_m(telemetry: Telemetry, port_b: Sequence[float]) -> np.ndarray:
    """Depth of the body origin (m) from the sensors: z = d_s - (R_b^n(eta_2) r_s)_z, with (1).

    d_s = ``sensor_depth_m`` (the port's depth, (p - p_atm)/(rho g)), eta_2 the sensed roll and pitch;
    (R r)_z = -sin(theta) r_x + sin(phi) cos(theta) r_y + cos(phi) cos(theta) r_z.
    """
    phi, theta = telemetry.ahrs_roll_rad, telemetry.ahrs_pitch_rad
    r_x, r_y, r_z = port_b
    offset = -np.sin(theta) * r_x + np.sin(phi) * np.cos(theta) * r_y + np.cos(phi) * np.cos(theta) * r_z
    return telemetry.sensor_depth_m - offset


def series(telemetry: Telemetry, column: str, sensed_column: str, signal: str,
           port_b: Sequence[float] | None = None) -> np.ndarray:
    """The tracked signal: ``column`` (true) or ``sensed_column``; the sensed depth is the body origin's."""
    if check_signal(signal) == "true":
        return telemetry[column]
    if sensed_column == "sensor_depth_m":
        return sensed_depth_m(telemetry, port_b if port_b is not None else sensor_port())
    return telemetry[sensed_column]


def window(telemetry: Telemetry, stages: Sequence[int] = PROCEDURE,
           until_release_plus_s: float | None = None) -> np.ndarray:
    """The samples counted: recorded in ``stages``, and not later than ``until_release_plus_s`` (s) after the
    first release (when given and the run released the object)."""
    mask = telemetry.stage_mask(tuple(int(s) for s in stages))
    if until_release_plus_s is not None:
        k = first_release_index(telemetry)
        if k is not None:
            mask &= telemetry.time_s <= telemetry.time_s[k] + until_release_plus_s + 1e-9
    return mask
