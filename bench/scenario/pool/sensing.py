"""``[pool.*]`` models of what the sensors report: attitude noise and vibration, pressure errors, latency.

Runtime: :mod:`bench.pool.sensing` (attached to the sensors of :mod:`bench.devices.sensors`).
Every parameter's name ends in its unit.  The equations and sources are in ``docs/sensors.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from ..schema import rule
from .base import PoolModel


@dataclass(frozen=True, kw_only=True)
class Ahrs(PoolModel):
    """AHRS in the pool: thruster vibration on gyro, accelerometer and attitude; slow attitude-filter error.

    Vibration is white at the sample rate with a standard deviation proportional to
    s = sqrt(mean_i (n_i / reference_rpm)^4) (rotor imbalance force ~ n^2; four rotors add in power);
    the attitude error of the filter is a first-order Gauss-Markov process per Euler angle.
    """

    reference_rpm: float = field(default=1000.0, metadata=rule(float, "rpm", minimum=1.0, doc=(
        "rotor speed at which the *_vibration_* values hold (all four rotors at this speed: s = 1)")))
    gyro_vibration_radps: float = field(default=0.02, metadata=rule(float, "rad/s", minimum=0.0, doc=(
        "1-sigma gyro vibration per axis at reference_rpm (assumed: 1 deg/s for a board on a ROV frame)")))
    accel_vibration_mps2: float = field(default=0.2, metadata=rule(float, "m/s2", minimum=0.0, doc=(
        "1-sigma accelerometer vibration per axis at reference_rpm (assumed: 0.02 g)")))
    attitude_vibration_rad: float = field(default=0.025, metadata=rule(float, "rad", minimum=0.0, doc=(
        "1-sigma vibration of the attitude solution per Euler angle at reference_rpm (paper Sec. 6.1.2: "
        "pitch noise of about 0.08 rad peak)")))
    tilt_drift_rad: float = field(default=0.003, metadata=rule(float, "rad", minimum=0.0, doc=(
        "stationary 1-sigma of the slowly varying roll and pitch error of the filter (assumed)")))
    yaw_drift_rad: float = field(default=0.02, metadata=rule(float, "rad", minimum=0.0, doc=(
        "stationary 1-sigma of the slowly varying yaw error (assumed: magnetometer near the pool's steel)")))
    drift_correlation_s: float = field(default=10.0, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True,
                                                                   doc="correlation time of the attitude error "
                                                                       "(assumed: seconds)"))


@dataclass(frozen=True, kw_only=True)
class DepthSensor(PoolModel):
    """Depth sensor in the pool: dynamic pressure of the robot's own motion, thruster wash, slow drift.

    dp = 0.5 rho C_p |v_n| v_n (v_n: the port's speed along its outward normal, up in {b}: positive while
    rising) + wash_Pa_per_N sum_i w_i |T_i| + a Gauss-Markov drift; added to the pressure before the
    datasheet noise and the quantisation of [sensors].
    """

    pressure_coefficient: float = field(default=1.0, metadata=rule(float, "1", doc=(
        "C_p of the port facing up: 1 = full stagnation pressure when rising (assumed)")))
    wash_Pa_per_N: float = field(default=-0.5, metadata=rule(float, "Pa/N", doc=(
        "static pressure at the port per N of thrust of a thruster (assumed: suction T/(4A) = 55 Pa/N at a "
        "T200 disc, decaying as (R/d)^3 to the port 0.19 m away: about -0.5 Pa/N)")))
    wash_weights: tuple[float, ...] = field(default=(1.0, 1.0, 1.0, 1.0), metadata=rule(
        "vector", "1", length=4, minimum=0.0, doc="weight of thrusters 1-4 (how near the port each one is)"))
    drift_Pa: float = field(default=20.0, metadata=rule(float, "Pa", minimum=0.0, doc=(
        "stationary 1-sigma of the slow drift (assumed: temperature of the enclosure, 2 mm of water)")))
    drift_correlation_s: float = field(default=60.0, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True,
                                                                   doc="correlation time of the drift (assumed)"))


@dataclass(frozen=True, kw_only=True)
class Latency(PoolModel):
    """Sensor-to-controller latency: the AHRS and depth messages carry the plant state of latency_s ago.

    In whole communication steps (round(latency_s / [scenario].step_s)); the messages are stamped with
    the time they are sent (see docs/controller.md).
    """

    latency_s: float = field(default=0.04, metadata=rule(float, "s", minimum=0.0, maximum=1.0, doc=(
        "AHRS filter delay and the autopilot-to-companion link (assumed: tens of ms)")))


#: name -> declaration, for :data:`bench.scenario.pool.MODELS`
MODELS: Mapping[str, type[PoolModel]] = MappingProxyType({
    "ahrs": Ahrs, "depth_sensor": DepthSensor, "latency": Latency,
})
