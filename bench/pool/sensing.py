"""The sensors in the pool: the runtime of ``[pool.ahrs]``, ``[pool.depth_sensor]``, ``[pool.latency]``.

Declared (parameters, units, sources) in :mod:`bench.scenario.pool.sensing`; equations and sources in
``docs/sensors.md``.  Each model is attached to its sensor (:func:`attach`) only when the scenario has it on
(``Pool.get(name)`` is not None), so a run without it reads the datasheet sensor alone.  Each draws from its own
child generator of the run's seed (:func:`bench.pool.noise.child_rng`), in a fixed order, a fixed number of normals per
sample whatever the rotor speeds: switching one model off never shifts another's noise, nor the draws of
the run's shared generator (datasheet noise, pilot, faults).
"""
from __future__ import annotations

import collections
import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..devices.sensors import DepthSensorModel, ImuAhrsModel
from ..fmu.variables import INDEX
from .noise import GaussMarkov, Normals, child_rng

I_W, I_P, I_Q = INDEX["w"], INDEX["p"], INDEX["q"]
I_THRUST = tuple(INDEX[f"thrust{i}"] for i in range(1, 5))


def vibration_scale(rpm: Sequence[float], reference_rpm: float) -> float:
    """s = sqrt(mean_i (n_i / n_ref)^4) (1): 1 with every rotor at ``reference_rpm``, 0 at rest.

    The imbalance force of a rotor grows with the square of its speed (m e omega^2); the four rotors turn at
    unrelated phases, so their vibrations add in power (variance ~ sum n_i^4).
    """
    if not rpm:
        return 0.0
    squares = [n * n for n in rpm]
    return math.sqrt(sum([q * q for q in squares]) / len(rpm)) / (reference_rpm * reference_rpm)


class AhrsPoolError:
    """What the pool adds to one AHRS sample: vibration (white, ~ s) and the filter's slow attitude error.

    Per sample, twelve standard normals from its generator, in this order: gyro vibration (p, q, r),
    accelerometer vibration (x, y, z), attitude vibration (roll, pitch, yaw), attitude drift (roll, pitch,
    yaw).  ``model``: a :class:`bench.scenario.pool.sensing.Ahrs`; ``period_s``: the AHRS sample interval.
    """

    def __init__(self, model: Any, rng: np.random.Generator, period_s: float) -> None:
        self.reference_rpm = model.reference_rpm
        self.vibration = (model.gyro_vibration_radps, model.accel_vibration_mps2, model.attitude_vibration_rad)
        sigma = (model.tilt_drift_rad, model.tilt_drift_rad, model.yaw_drift_rad)
        self.drift = GaussMarkov(sigma, model.drift_correlation_s, period_s, start=rng.standard_normal(3).tolist())
        self.normals = Normals(rng, 12)      # after the drift's start: the generator's next draws

    def sample(self, rpm: Sequence[float]) -> tuple[list[float], list[float], list[float]]:
        """(gyro rad/s, specific force m/s^2, Euler angles rad) errors of one sample at rotor speeds ``rpm``."""
        z = self.normals.take()
        s = vibration_scale(rpm, self.reference_rpm)
        g, a, e = (s * sigma for sigma in self.vibration)
        d = self.drift.drive(z[9:])
        return ([g * z[0], g * z[1], g * z[2]], [a * z[3], a * z[4], a * z[5]],
                [e * z[6] + d[0], e * z[7] + d[1], e * z[8] + d[2]])


class DepthPoolError:
    """What the pool adds to the pressure at the port (Pa): dynamic pressure, thruster wash, slow drift.

    dp = 0.5 rho C_p |v_n| v_n + wash_Pa_per_N sum_i w_i |T_i| + d (see docs/sensors.md), with v_n the port's
    speed along its outward normal -z_b (up): v_n = -(nu_1 + nu_2 x r_s)_z = -(w + p r_y - q r_x), positive
    while the robot rises (the port then faces into the flow).  One standard normal per sample (the drift).
    ``model``: a :class:`bench.scenario.pool.sensing.DepthSensor`; ``plant``: rho (kg/m^3) and the port
    position sensor_x, sensor_y (m, {b}) of [plant].
    """

    def __init__(self, model: Any, rng: np.random.Generator, period_s: float, plant: Mapping[str, float]) -> None:
        self.half_rho_cp = 0.5 * plant["rho"] * model.pressure_coefficient      # Pa s^2/m^2
        self.r_x, self.r_y = plant["sensor_x"], plant["sensor_y"]
        self.wash = [model.wash_Pa_per_N * w for w in model.wash_weights]       # Pa/N per thruster
        self.drift = GaussMarkov((model.drift_Pa,), model.drift_correlation_s, period_s, start=(rng.standard_normal(),))
        self.normals = Normals(rng, 1)

    def port_speed_up_mps(self, y: Sequence[float]) -> float:
        """v_n (m/s): the port's velocity along -z_b, from nu of the plant outputs ``y``."""
        return -(y[I_W] + y[I_P] * self.r_y - y[I_Q] * self.r_x)

    def dynamic_Pa(self, y: Sequence[float]) -> float:
        v = self.port_speed_up_mps(y)
        return self.half_rho_cp * abs(v) * v

    def wash_Pa(self, y: Sequence[float]) -> float:
        return sum([k * abs(y[i]) for k, i in zip(self.wash, I_THRUST)])

    def error_Pa(self, y: Sequence[float]) -> float:
        """The pool's pressure error (Pa) of one sample taken at the plant outputs ``y``."""
        drift = self.drift.drive(self.normals.take())[0]
        return self.dynamic_Pa(y) + self.wash_Pa(y) + drift


class Delay:
    """A ring buffer of ``steps`` communication steps: :meth:`push` gives what was pushed ``steps`` pushes ago.

    Until that many pushes, the first item pushed (the state at t = 0: the plant's history before the run
    is its start).  ``steps = 0`` gives the item pushed.
    """

    def __init__(self, steps: int) -> None:
        if steps < 0:
            raise ValueError(f"Delay: steps must be >= 0, got {steps}")
        self.steps = steps
        self._items: collections.deque = collections.deque(maxlen=steps + 1)

    def push(self, item: Any) -> Any:
        self._items.append(item)
        return self._items[0]


def latency_steps(latency_s: float, step_s: float) -> int:
    """``latency_s`` in whole communication steps of ``step_s`` (s), rounded to the nearest."""
    return int(round(latency_s / step_s))


def attach(sensor, pool, seed: int, step_s: float, plant: Mapping[str, float]):
    """Give ``sensor`` (an AHRS or depth sensor of :mod:`bench.devices.sensors`) the models of ``pool`` that are
    on (``pool.get(name)``); returns the sensor.  ``plant``: the run's [plant] values (udrobot.toml with the
    scenario's overrides)."""
    latency = pool.get("latency")
    if latency is not None:
        sensor.delay = Delay(latency_steps(latency.latency_s, step_s))
    if isinstance(sensor, ImuAhrsModel) and (model := pool.get("ahrs")) is not None:
        sensor.pool = AhrsPoolError(model, child_rng(seed, "ahrs"), sensor.rate.period_s)
    if isinstance(sensor, DepthSensorModel) and (model := pool.get("depth_sensor")) is not None:
        sensor.pool = DepthPoolError(model, child_rng(seed, "depth_sensor"), sensor.rate.period_s, plant)
    return sensor
