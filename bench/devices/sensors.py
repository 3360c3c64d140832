"""Emulated autopilot sensors: IMU/AHRS (ahrs.Solution) and depth sensor (air_data.StaticPressure).

Noise comes from the ``numpy.random.Generator`` passed in, drawn in a fixed
order, so a run with the same seed repeats exactly.  White noise of density
D (unit/sqrt(Hz)) sampled at ``rate_hz`` has the standard deviation
D * sqrt(rate_hz) per sample.  Parameters: the ``[sensors]`` values of
``bench/udrobot.toml``.

Both are :class:`Sensor` nodes, with the fault hooks :attr:`Sensor.mode`
(:class:`SensorMode`: ok, dropout, freeze) and :attr:`Sensor.bias` (added to
the truth: rad/s on every gyro axis, Pa on the pressure).  They publish in the
first pass of a step (:meth:`Sensor.samples`): the controller answers them.

The pool (:mod:`bench.pool.sensing`, ``[pool.*]`` of the scenario) may
add, per sensor, :attr:`Sensor.delay` (the readings are of the plant outputs and
rotor speeds of ``latency_s`` ago) and ``pool`` (vibration and attitude drift on
the AHRS; dynamic pressure, thruster wash and drift on the depth sensor).  Both
are None unless the scenario has them on; then nothing differs from a sensor
without a pool.  :attr:`Sensor.rotor_rpm` is set by the restbus before each
:meth:`~bench.devices.base.Device.sense`: the rotor speeds over the last step.
"""
from __future__ import annotations

import enum
import math
from typing import Mapping, NamedTuple, Sequence

import numpy as np

from bench.canbus import codec, ids
from bench.canbus.attitude import body_to_ned_matrix, euler_from_quaternion_xyzw, quaternion_xyzw_from_euler
from bench.canbus.clock import RateClock
from bench.devices.base import Device, Outgoing
from bench.fmu.variables import INDEX

I_PHI, I_THETA, I_PSI, I_P, I_Q, I_R = (INDEX[n] for n in ("phi", "theta", "psi", "p", "q", "r"))
I_FX, I_FY, I_FZ, I_PRESSURE = (INDEX[n] for n in ("f_x", "f_y", "f_z", "pressure"))


class SensorMode(enum.Enum):
    """What a sensor publishes: its readings, nothing (NodeStatus neither), or its last reading again."""

    OK = "ok"
    DROPOUT = "dropout"
    FREEZE = "freeze"


class Sensor(Device):
    """A sensor node: its readings and NodeStatus go out in the first pass of a step, the data message last.

    Fault hooks: :attr:`mode` and :attr:`bias`.  Frozen, it repeats its last data
    message with a new timestamp (where the message has one); in dropout it sends
    nothing.  Its readings are drawn whatever the mode, so that a fault never shifts
    the noise of the run.  :meth:`sent` sees every data message it publishes.
    """

    def __init__(self, node_id) -> None:
        super().__init__(node_id)
        self.mode = SensorMode.OK
        self.bias = 0.0
        self._frozen: Outgoing | None = None
        self.rotor_rpm: Sequence[float] = ()      # rotor speeds (rpm) over [t_k-1, t_k], set by the restbus
        self.delay = None                         # [pool.latency]: a bench.pool.sensing.Delay
        self.pool = None                          # [pool.ahrs] / [pool.depth_sensor] runtime, or None

    def history(self, y) -> tuple[Sequence[float], Sequence[float]]:
        """The plant outputs and rotor speeds this reading is of: those of now, or of ``latency_s`` ago."""
        if self.delay is None:
            return y, self.rotor_rpm
        return self.delay.push((y, self.rotor_rpm))

    def samples(self, t: float) -> list[Outgoing]:
        data = self.outputs(t)
        status = [Outgoing(self.node_status(t), ids.PRIORITY_LOW)] if self._node_status.due(t) else []
        if self.mode is SensorMode.DROPOUT:
            return []
        if self.mode is SensorMode.FREEZE and self._frozen is not None:
            frozen = self._frozen
            if hasattr(frozen.payload, "timestamp"):
                frozen.payload.timestamp.usec = int(round(t * 1e6))
            data = [frozen] * len(data)
            out = data + status
        else:
            if data:
                self._frozen = data[-1]
            out = status + data
        for o in data:
            self.sent(o.payload)
        return out

    def messages(self, t: float) -> list[Outgoing]:
        return []

    def sent(self, payload) -> None:
        """A data message of this sensor went out (whatever the bus then did to it)."""


def specific_force_body(accel_ned_m_s2: Sequence[float], euler_rad: Sequence[float], g_m_s2: float) -> np.ndarray:
    """What an accelerometer reads (m/s^2, body axes): f_b = R_I^B(eta_2) (a_i - (0, 0, g)), with (1).

    NED has z down, so a vehicle at rest and level reads (0, 0, -g).
    """
    r_bi = np.array(body_to_ned_matrix(*euler_rad))  # body -> NED
    return r_bi.T @ (np.asarray(accel_ned_m_s2, dtype=float) - np.array([0.0, 0.0, g_m_s2]))


class AhrsSample(NamedTuple):
    """One noisy AHRS output: Euler angles (rad), body rates (rad/s), specific force (m/s^2)."""

    euler_rad: tuple[float, float, float]
    omega_rad_s: tuple[float, float, float]
    specific_force_m_s2: tuple[float, float, float]


class ImuAhrsModel(Sensor):
    """IMU + attitude filter of the autopilot board, publishing ahrs.Solution at ``rate_hz``.

    Gyro: truth + bias + white noise; accelerometer: specific force + white
    noise; attitude: Euler angles + white noise ``attitude_noise`` (rad) each.
    :attr:`readout` is what the last ahrs.Solution sent says, as the controller
    decodes it: Euler angles (rad), body rates (rad/s), specific force (m/s^2).
    """

    def __init__(self, params: Mapping[str, float], rng: np.random.Generator, rate_hz: float) -> None:
        super().__init__(ids.NodeId.AHRS)
        self.readout: tuple[float, ...] = (math.nan,) * 9
        self.rng = rng
        self.rate = RateClock(rate_hz)
        self.gyro_sigma = params["gyro_noise_density"] * math.sqrt(rate_hz)     # rad/s
        self.accel_sigma = params["accel_noise_density"] * math.sqrt(rate_hz)   # m/s^2
        self.attitude_sigma = params["attitude_noise"]                          # rad
        self.gyro_bias = np.full(3, params["gyro_bias"])                        # rad/s
        self._sigma = [self.gyro_sigma] * 3 + [self.accel_sigma] * 3 + [self.attitude_sigma] * 3
        self._truth = AhrsSample((0.0,) * 3, (0.0,) * 3, (0.0,) * 3)
        self._rpm: Sequence[float] = ()

    def set_truth(self, euler_rad: Sequence[float], omega_rad_s: Sequence[float],
                  specific_force_m_s2: Sequence[float]) -> None:
        """The true attitude eta_2 (rad), body rates nu_2 (rad/s) and specific force (m/s^2, body)."""
        self._truth = AhrsSample(_vector3(euler_rad), _vector3(omega_rad_s), _vector3(specific_force_m_s2))

    def sense(self, y) -> None:
        y, self._rpm = self.history(y)
        b = self.bias
        self.set_truth((y[I_PHI], y[I_THETA], y[I_PSI]), (y[I_P] + b, y[I_Q] + b, y[I_R] + b),
                       (y[I_FX], y[I_FY], y[I_FZ]))

    def sent(self, payload) -> None:
        self.readout = (*euler_from_quaternion_xyzw(codec.values(payload.orientation_xyzw)),
                        *codec.values(payload.angular_velocity), *codec.values(payload.linear_acceleration))

    def due(self, t: float) -> bool:
        return self.rate.due(t)

    def sample(self) -> AhrsSample:
        """A noisy reading of the truth (draws gyro, accelerometer, attitude noise in that order,
        nine standard normals from one call, scaled: the numbers ``rng.normal(0, sigma)`` gives);
        plus the pool's vibration and attitude drift at the rotor speeds of the reading, when on."""
        truth = self._truth
        n = [s * z for s, z in zip(self._sigma, self.rng.standard_normal(9).tolist())]
        if self.pool is not None:
            dw, df, de = self.pool.sample(self._rpm)
            n = [a + b for a, b in zip(n, dw + df + de)]
        b = self.gyro_bias.tolist()
        w, f, e = truth.omega_rad_s, truth.specific_force_m_s2, truth.euler_rad
        return AhrsSample((e[0] + n[6], e[1] + n[7], e[2] + n[8]),
                          (w[0] + b[0] + n[0], w[1] + b[1] + n[1], w[2] + b[2] + n[2]),
                          (f[0] + n[3], f[1] + n[4], f[2] + n[5]))

    def solution(self, t: float) -> codec.Record:
        """ahrs.Solution of a fresh sample; timestamp = simulated time ``t`` (us)."""
        sample = self.sample()
        return codec.message(
            ids.DataTypeId.AHRS_SOLUTION,
            timestamp={"usec": int(round(t * 1e6))},
            orientation_xyzw=quaternion_xyzw_from_euler(*sample.euler_rad),
            angular_velocity=sample.omega_rad_s,
            linear_acceleration=sample.specific_force_m_s2,
        )

    def outputs(self, t: float) -> list[Outgoing]:
        return [Outgoing(self.solution(t), ids.PRIORITY_HIGH)] if self.due(t) else []


def _vector3(values: Sequence[float]) -> tuple[float, float, float]:
    x, y, z = values
    return float(x), float(y), float(z)


class DepthSensorModel(Sensor):
    """Pressure sensor (MS5837 class) publishing air_data.StaticPressure (absolute Pa) at ``rate_hz``.

    Reading = round((p + noise) / depth_resolution) * depth_resolution; the
    message's variance is depth_noise^2 + depth_resolution^2 / 12 (Pa^2).
    :attr:`reading_Pa` is the pressure of the last message sent.
    """

    def __init__(self, params: Mapping[str, float], rng: np.random.Generator, rate_hz: float) -> None:
        super().__init__(ids.NodeId.DEPTH)
        self.rng = rng
        self.rate = RateClock(rate_hz)
        self.resolution_Pa = params["depth_resolution"]
        self.noise_Pa = params["depth_noise"]
        if not self.resolution_Pa > 0:
            raise ValueError(f"DepthSensorModel: depth_resolution must be > 0 Pa, got {self.resolution_Pa}")
        self.variance_Pa2 = self.noise_Pa**2 + self.resolution_Pa**2 / 12
        self.pressure_Pa = 0.0
        self.reading_Pa = math.nan
        self._y: Sequence[float] = ()

    def sense(self, y) -> None:
        y, _ = self.history(y)
        self._y = y
        self.set_truth(y[I_PRESSURE] + self.bias)

    def sent(self, payload) -> None:
        self.reading_Pa = payload.static_pressure

    def set_truth(self, pressure_Pa: float) -> None:
        """True absolute pressure at the sensor port (Pa)."""
        self.pressure_Pa = float(pressure_Pa)

    def due(self, t: float) -> bool:
        return self.rate.due(t)

    def reading(self) -> float:
        """A noisy, quantised pressure reading (Pa); with the pool's error at the plant outputs of the
        reading, when on (drawn from the pool's own generator, before the datasheet noise)."""
        pressure = self.pressure_Pa if self.pool is None else self.pressure_Pa + self.pool.error_Pa(self._y)
        noisy = pressure + self.rng.normal(0.0, self.noise_Pa)
        return round(noisy / self.resolution_Pa) * self.resolution_Pa

    def static_pressure(self) -> codec.Record:
        return codec.message(ids.DataTypeId.STATIC_PRESSURE, static_pressure=self.reading(),
                             static_pressure_variance=self.variance_Pa2)

    def outputs(self, t: float) -> list[Outgoing]:
        return [Outgoing(self.static_pressure(), ids.PRIORITY_HIGH)] if self.due(t) else []
