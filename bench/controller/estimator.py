"""State estimation from the bus's sensor messages: what (21) needs for each subsystem.

Per AHRS sample (time t from its timestamp, simulated seconds) the estimator gives
x, x' and x'' of the four subsystems:

- Attitude eta_2 = (phi, theta, psi) from the ahrs.Solution quaternion
  (orientation_xyzw, scalar last, NED -> body by the ZYX angles, so that R(q) maps body
  vectors to NED: R(q) = R_b^n = (R_I^B)^T of (1)); the convention is the bus's own,
  bench.canbus.attitude, shared with the AHRS that publishes it.
- Euler rates eta_2' = T(eta_2)^-1 nu_2 from the gyro body rates (p, q, r): the exact
  inverse of (2), not the small-angle eta' ~ nu of Section 3 (they agree near level).
- Euler accelerations eta_2'' by a first-order filtered derivative of eta_2'
  (s / (tau s + 1), tau = 1 / (2 pi f_c), f_c = ``angular_accel_cutoff_hz``).
- Depth of the body origin z from air_data.StaticPressure:
  z = (p - p_atm) / (rho g) - (R_b^n r_sensor)_z, the sensor port being at r_sensor in {b}.
- Vertical acceleration from the accelerometer's specific force f (body, m/s^2):
  z'' = (R_b^n f)_z + g in NED (z down); at rest f = (0, 0, -g) gives 0.  A first-order
  low-pass of cut-off ``linear_accel_cutoff_hz`` smooths it.
- Vertical velocity z' by a complementary filter: the filtered derivative of z at
  low frequency, the integral of z'' above the cut-off ``depth_rate_cutoff_hz``:
      z'_k = a (z'_{k-1} + (z''_{k-1} + z''_k) dt / 2) + (1 - a) (z_k - z_{k-1}) / dt,   a = exp(-dt / tau).
  With ``depth_rate_accel_aided = False`` the z'' term is left out and this is the plain
  filtered derivative.

Every filter runs on the message timestamps (dt from one sample to the next), never
on the wall clock.  A pressure sample is taken at the next AHRS sample's time.

Single-frame DroneCAN transfers carry no transfer CRC (on CAN FD every sensor message
is one frame), so a sample that no sensor could give is a glitch and raises
ValueError before any filter is touched: a gyro rate or a specific force beyond the
IMU's range, an attitude that jumps more than ``MAX_ATTITUDE_JUMP_RAD`` in one
sample (unless it persists, then it is real), a pressure out of range or jumping
more than ``MAX_DEPTH_JUMP_M`` (the same rule).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence


from bench.canbus.attitude import euler_from_quaternion_xyzw


class FilteredDerivative:
    """First-order filtered derivative y = s / (tau s + 1) x on irregular timestamps.

    The finite difference over each sample interval is held and low-passed exactly:
    y_k = a y_{k-1} + (1 - a) (x_k - x_{k-1}) / dt, a = exp(-dt / tau).  The first
    sample gives 0.  ``cutoff_hz`` is f_c = 1 / (2 pi tau).
    """

    def __init__(self, cutoff_hz: float):
        if not cutoff_hz > 0.0:
            raise ValueError(f"filtered derivative: cutoff_hz={cutoff_hz!r}; expected > 0 Hz")
        self.tau_s = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self.t_s: float | None = None
        self.x = 0.0
        self.y = 0.0
        self.feedthrough = 0.0

    def update(self, t_s: float, x: float, feedthrough: float = 0.0) -> float:
        """Add the sample x at time t_s (s); ``feedthrough`` (units of y per s) is integrated
        into the prediction (the complementary-filter form, trapezoidal rule).  A
        repeated or older timestamp replaces the sample without advancing the filter."""
        if self.t_s is None:
            self.t_s, self.x, self.feedthrough = t_s, x, feedthrough
            return self.y
        dt = t_s - self.t_s
        if dt <= 0.0:
            self.x, self.feedthrough = x, feedthrough
            return self.y
        a = math.exp(-dt / self.tau_s)
        self.y = a * (self.y + 0.5 * (self.feedthrough + feedthrough) * dt) + (1.0 - a) * (x - self.x) / dt
        self.t_s, self.x, self.feedthrough = t_s, x, feedthrough
        return self.y


class LowPass:
    """First-order low-pass 1 / (tau s + 1), exact for a held input, on timestamps.

    ``cutoff_hz`` None passes the input through unfiltered.
    """

    def __init__(self, cutoff_hz: float | None):
        if cutoff_hz is not None and not cutoff_hz > 0.0:
            raise ValueError(f"low-pass: cutoff_hz={cutoff_hz!r}; expected > 0 Hz or None")
        self.tau_s = None if cutoff_hz is None else 1.0 / (2.0 * math.pi * cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self.t_s: float | None = None
        self.y = 0.0

    def update(self, t_s: float, x: float) -> float:
        if self.tau_s is None or self.t_s is None:
            self.t_s, self.y = t_s, x
            return self.y
        dt = t_s - self.t_s
        if dt > 0.0:
            a = math.exp(-dt / self.tau_s)
            self.y = a * self.y + (1.0 - a) * x
            self.t_s = t_s
        return self.y


def attitude_from_quaternion(q_xyzw: Sequence[float]) -> tuple[float, float, float]:
    """eta_2 = (phi, theta, psi) (rad) of an ahrs.Solution quaternion, in the bus's one
    convention (bench.canbus.attitude)."""
    try:
        x, y, z, w = (float(c) for c in q_xyzw)
    except (TypeError, ValueError):
        x = y = z = w = math.nan
    norm = math.hypot(x, y, z, w)                # nan or inf when a component is not finite
    if not 1e-6 <= norm < math.inf:
        raise ValueError(f"ahrs.Solution.orientation_xyzw={tuple(q_xyzw)!r}: expected a finite non-zero quaternion")
    return euler_from_quaternion_xyzw((x, y, z, w))


def down_axis(eta2: Sequence[float]) -> tuple[float, float, float]:
    """The NED down axis in {b}: R_I^B(eta_2) e_3 of (1), i.e. the third row of R_b^n.
    (R_b^n v)_z = down_axis . v for any body vector v."""
    phi, theta, _ = eta2
    c_th = math.cos(theta)
    return (-math.sin(theta), c_th * math.sin(phi), c_th * math.cos(phi))


def euler_rates(eta2: Sequence[float], nu2: Sequence[float]) -> tuple[float, float, float]:
    """eta_2' = T(eta_2)^-1 nu_2 (rad/s): the inverse of (2).  Singular at theta = +-pi/2,
    where cos(theta) is held at 1e-3 so that the estimate stays finite."""
    phi, theta, _ = eta2
    p, q, r = nu2
    c_th = math.cos(theta)
    c_th = math.copysign(max(abs(c_th), 1e-3), c_th)
    s_ph, c_ph, t_th = math.sin(phi), math.cos(phi), math.sin(theta) / c_th
    return (p + s_ph * t_th * q + c_ph * t_th * r, c_ph * q - s_ph * r, (s_ph * q + c_ph * r) / c_th)


@dataclass(frozen=True)
class EstimatorSettings:
    """Cut-off frequencies (Hz) of the estimator's filters."""

    depth_rate_cutoff_hz: float = 1.0
    depth_rate_accel_aided: bool = True
    linear_accel_cutoff_hz: float | None = 5.0
    angular_accel_cutoff_hz: float = 5.0


@dataclass(frozen=True)
class State:
    """Estimated state at ``time_s`` (s).  x, x', x'' in the subsystem order
    depth (m, m/s, m/s^2), roll, pitch, yaw (rad, rad/s, rad/s^2)."""

    time_s: float
    x: tuple[float, float, float, float]
    x_dot: tuple[float, float, float, float]
    x_ddot: tuple[float, float, float, float]


class Estimator:
    """Turns sensor messages into the state of the four subsystems (see the module doc).

    ``plant`` gives p_atm (Pa), rho (kg/m^3), g (m/s^2) and the sensor port
    sensor_x/y/z (m, in {b}).
    """

    MAX_DEPTH_M = 300.0               # deeper than any pool or tether: a pressure beyond is garbage
    MAX_ABOVE_SURFACE_PA = 20_000.0   # weather and altitude below the water's p_atm, with margin
    MAX_DEPTH_JUMP_M = 0.5            # between two samples (25 m/s at 50 Hz): more is a glitch ...
    MAX_OUTLIERS = 10                 # ... unless it persists this many samples (then it is real)
    MAX_RATE_RADPS = 34.9             # the gyro's full scale (MPU-6000: 2000 deg/s)
    MAX_SPECIFIC_FORCE_MPS2 = 156.9   # the accelerometer's full scale (16 g)
    MAX_ATTITUDE_JUMP_RAD = 0.35      # between two samples (35 rad/s at 100 Hz, beyond the gyro): a glitch

    def __init__(self, plant: Mapping[str, float], settings: EstimatorSettings = EstimatorSettings()):
        self.p_atm, self.rho, self.g = plant["p_atm"], plant["rho"], plant["g"]
        self._accepted_pa: float | None = None
        self._outliers = 0
        self.r_sensor = (plant["sensor_x"], plant["sensor_y"], plant["sensor_z"])
        self.settings = settings
        self._depth_rate = FilteredDerivative(settings.depth_rate_cutoff_hz)
        self._accel_z = LowPass(settings.linear_accel_cutoff_hz)
        self._euler_accel = [FilteredDerivative(settings.angular_accel_cutoff_hz) for _ in range(3)]
        self._pressure_pa: float | None = None
        self.depth_m: float | None = None
        self._accepted_q: tuple[float, float, float, float] | None = None
        self._q_outliers = 0

    def reset(self) -> None:
        """Forget the filter histories and the depth (after a sensor outage); a pressure
        sample not used yet is kept."""
        self._depth_rate.reset()
        self._accel_z.reset()
        for f in self._euler_accel:
            f.reset()
        self.depth_m = None
        self._accepted_pa, self._outliers = None, 0    # after an outage any depth is believable
        self._accepted_q, self._q_outliers = None, 0   # ... and any attitude

    @property
    def pressure_pending(self) -> bool:
        """A pressure sample waits for the next AHRS sample."""
        return self._pressure_pa is not None

    def pressure(self, static_pressure_pa: float) -> None:
        """A new air_data.StaticPressure sample (absolute Pa), used at the next AHRS sample."""
        if not math.isfinite(static_pressure_pa):
            raise ValueError(f"air_data.StaticPressure.static_pressure={static_pressure_pa!r}: expected a finite Pa")
        low, high = self.p_atm - self.MAX_ABOVE_SURFACE_PA, self.p_atm + self.rho * self.g * self.MAX_DEPTH_M
        if not low <= static_pressure_pa <= high:   # single-frame messages carry no transfer CRC
            raise ValueError(f"air_data.StaticPressure.static_pressure={static_pressure_pa:.6g} Pa: expected "
                             f"{low:.6g}..{high:.6g} Pa (the surface to {self.MAX_DEPTH_M:g} m)")
        last = self._accepted_pa
        jump = self.rho * self.g * self.MAX_DEPTH_JUMP_M
        if last is not None and abs(static_pressure_pa - last) > jump and self._outliers < self.MAX_OUTLIERS:
            self._outliers += 1                          # a glitch (a flipped bit): keep the last good sample
            raise ValueError(f"air_data.StaticPressure.static_pressure={static_pressure_pa:.6g} Pa: expected "
                             f"within {jump:.6g} Pa of the last sample ({last:.6g} Pa)")
        self._outliers = 0
        self._accepted_pa = self._pressure_pa = float(static_pressure_pa)

    def update(self, t_s: float, q_xyzw, angular_velocity_radps, specific_force_mps2) -> State:
        """One ahrs.Solution sample at simulated time t_s (s): the state of the subsystems.

        A non-finite or implausible field raises ValueError (naming it) before any filter is touched."""
        eta2 = attitude_from_quaternion(q_xyzw)
        omega = _finite3("angular_velocity", angular_velocity_radps, self.MAX_RATE_RADPS, "rad/s")
        force = _finite3("linear_acceleration", specific_force_mps2, self.MAX_SPECIFIC_FORCE_MPS2, "m/s^2")
        self._check_attitude_jump(q_xyzw)
        down = down_axis(eta2)
        eta2_dot = euler_rates(eta2, omega)
        eta2_ddot = tuple(f.update(t_s, rate) for f, rate in zip(self._euler_accel, eta2_dot))
        z_ddot = self._accel_z.update(t_s, _dot(down, force) + self.g)           # (R_b^n f)_z + g
        if self._pressure_pa is not None:
            # depth of the body origin from the sensor port's depth and the attitude
            self.depth_m = (self._pressure_pa - self.p_atm) / (self.rho * self.g) - _dot(down, self.r_sensor)
            self._pressure_pa = None
            aid = z_ddot if self.settings.depth_rate_accel_aided else 0.0
            self._depth_rate.update(t_s, self.depth_m, aid)
        z = self.depth_m if self.depth_m is not None else math.nan
        return State(t_s, (z, *eta2), (self._depth_rate.y, *eta2_dot), (z_ddot, *eta2_ddot))


    def _check_attitude_jump(self, q_xyzw) -> None:
        """The rotation from the last accepted attitude, 2 acos|q1.q2| (rad), must be believable."""
        x, y, z, w = q_xyzw
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        q = (x / norm, y / norm, z / norm, w / norm)
        last = self._accepted_q
        if last is not None and self._q_outliers < self.MAX_OUTLIERS:
            cos_half = min(1.0, abs(q[0] * last[0] + q[1] * last[1] + q[2] * last[2] + q[3] * last[3]))
            angle = 2.0 * math.acos(cos_half)
            if angle > self.MAX_ATTITUDE_JUMP_RAD:
                self._q_outliers += 1
                raise ValueError(f"ahrs.Solution.orientation_xyzw={tuple(q_xyzw)!r}: turned {angle:.3g} rad since "
                                 f"the last sample; expected at most {self.MAX_ATTITUDE_JUMP_RAD:g} rad")
        self._accepted_q, self._q_outliers = q, 0


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _finite3(name: str, value: Sequence[float], limit: float, unit: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        x = y = z = math.nan
    if not (-limit <= x <= limit and -limit <= y <= limit and -limit <= z <= limit):    # False for nan
        raise ValueError(f"ahrs.Solution.{name}={tuple(value)!r}: expected 3 finite values within "
                         f"+-{limit:g} {unit} (the IMU's full scale)")
    return x, y, z
