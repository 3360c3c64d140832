"""The controller of Section 4, free of any bus: sensor samples in, commands out.

``Controller`` runs one decoupled law (21) per subsystem (depth, roll, pitch, yaw)
on the estimated state, allocates the wrench to the four thrusters (15) and turns
thrusts into esc.RawCommand values.  It computes exactly one :class:`Command` per
AHRS sample; simulated time is what the messages' timestamps say, never the wall
clock.  Failsafe: when the AHRS or the depth sensor has been silent for more than
``sensor_timeout_s`` of simulated time, thrust is zero, the mode FAILSAFE and the
health ERROR; the process shell then sends a zero command on every pilot setpoint
(:meth:`Controller.on_setpoint` returns it).
"""
from __future__ import annotations

import collections
import dataclasses
import enum
import logging
import math
from dataclasses import dataclass
from typing import Sequence


from bench.canbus.ids import ESC_NODES
from bench.controller.allocation import Allocator, Saturation, ThrustCurve, allocation_rows
from bench.controller.config import ControllerConfig
from bench.controller.estimator import Estimator, State
from bench.controller.gains import AXES
from bench.controller.health import EscHealth
from bench.controller.law import AxisLaw, Reference, ReferenceModel

log = logging.getLogger("bench.controller")


class Mode(enum.IntEnum):
    """udrobot.ControllerStatus.mode."""

    DISARMED = 0
    ACTIVE = 1
    FAILSAFE = 2


class Health(enum.IntEnum):
    """uavcan.protocol.NodeStatus.health."""

    OK = 0
    WARNING = 1
    ERROR = 2


@dataclass(frozen=True)
class Setpoint:
    """udrobot.PilotSetpoint: references depth_m (m, down), roll/pitch/yaw (rad),
    the gripper request and the arming switch; ``time_s`` (s) or None if unknown."""

    time_s: float | None
    depth_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    gripper_close: bool
    armed: bool

    def references(self) -> tuple[float, float, float, float]:
        return (self.depth_m, self.roll_rad, self.pitch_rad, self.yaw_rad)


@dataclass(frozen=True)
class Command:
    """What the controller does for one sample at ``time_s`` (s): ``raw`` esc.RawCommand
    values of thrusters 1-4, the commanded ``wrench`` [F_Z (N), tau_X, tau_Y, tau_Z (N m)]
    after saturation, the ``thrust`` of thrusters 1-4 (N), saturation code and mode."""

    time_s: float
    raw: tuple[int, int, int, int]
    wrench: tuple[float, float, float, float]
    thrust: tuple[float, float, float, float]
    saturation: Saturation
    mode: Mode

    @classmethod
    def zero(cls, time_s: float, mode: Mode) -> "Command":
        return cls(time_s, (0, 0, 0, 0), (0.0,) * 4, (0.0,) * 4, Saturation.NONE, mode)


class Controller:
    """Decoupled acceleration-feedback controller (Section 4) for one robot configuration."""

    def __init__(self, config: ControllerConfig, esc_node_ids: Sequence[int] = ESC_NODES):
        self.config = config
        self.gains = config.gains()
        plant = config.plant
        buoyancy_n = (plant["rho"] * plant["volume"] - plant["m"]) * plant["g"]   # B - W of (18), N
        self.laws = {
            axis: AxisLaw(
                self.gains[axis],
                wrap=axis == "yaw",
                acceleration_feedback=config.axes[axis].acceleration_feedback,
                bias=buoyancy_n if axis == "depth" and config.buoyancy_feedforward else 0.0,
            )
            for axis in AXES
        }
        self.reference_models = {
            axis: ReferenceModel(design.reference_omega, wrap=axis == "yaw")
            for axis, design in config.axes.items() if design.reference_omega is not None
        }
        self.estimator = Estimator(plant, config.estimator)
        self.curve = ThrustCurve(plant, config.esc)
        self.allocator = Allocator(allocation_rows(plant["alpha"], plant["x_bar"], plant["y_bar"]), self.curve.limits_n)
        self.escs = EscHealth(esc_node_ids, hold_s=config.esc_warning_hold_s)
        self.setpoint: Setpoint | None = None
        self.now_s: float | None = None
        self.mode = Mode.DISARMED
        self.saturation = Saturation.NONE
        self.esc_problems: dict[int, str] = {}
        self._start_s: float | None = None
        self._ahrs_s: float | None = None
        self._pressure_s: float | None = None
        self._warned_time = False
        self._last: Command | None = None
        #: Messages ignored because a field was not usable, by message name.
        self.rejected: collections.Counter[str] = collections.Counter()

    # ------------------------------------------------------------------ inputs
    def on_setpoint(self, setpoint: Setpoint) -> Command | None:
        """A pilot setpoint.  Returns the zero command to send while in failsafe, else None.
        A setpoint with a non-finite reference is ignored (the previous one stays)."""
        self._advance(setpoint.time_s)
        if all(math.isfinite(v) for v in setpoint.references()):
            self.setpoint = setpoint
        else:
            self._reject("udrobot.PilotSetpoint", f"references {setpoint.references()} must be finite; ignored")
        if self.now_s is not None and "ahrs" in self.stale_sensors():
            self._set_mode(Mode.FAILSAFE)
            return Command.zero(self.now_s, Mode.FAILSAFE)
        return None

    def on_pressure(self, static_pressure_pa: float) -> None:
        """An air_data.StaticPressure sample (absolute Pa); it is used at the next AHRS sample."""
        try:
            self.estimator.pressure(static_pressure_pa)
        except ValueError as exc:
            self._reject("air_data.StaticPressure", f"{exc}; ignored")
            return
        if self.now_s is not None:      # it carries no timestamp: received at the latest known time
            self._pressure_s = self.now_s

    def on_esc_status(self, esc_index: int, error_count: int) -> None:
        if self.now_s is not None:
            self.escs.on_status(self.now_s, esc_index, error_count)

    def on_node_status(self, node_id: int, health: int) -> None:
        if self.now_s is not None:
            self.escs.on_node_status(self.now_s, node_id, health)

    def on_ahrs(self, time_s: float, orientation_xyzw, angular_velocity_radps, linear_acceleration_mps2) -> Command:
        """One ahrs.Solution sample at simulated time ``time_s`` (s): the command for it."""
        if not math.isfinite(time_s):
            raise ValueError(f"ahrs.Solution.timestamp={time_s!r}: expected a finite time in s")
        if self._ahrs_s is not None and time_s - self._ahrs_s > self.config.sensor_timeout_s:
            self.estimator.reset()            # an outage: old filter histories mean nothing
        if self._ahrs_s is not None and time_s <= self._ahrs_s and not self._warned_time:
            log.warning("ahrs.Solution timestamp %.6f s does not advance (last %.6f s): filters hold",
                        time_s, self._ahrs_s)
            self._warned_time = True
        self._advance(time_s)
        pending = self.estimator.pressure_pending
        try:
            state = self.estimator.update(time_s, orientation_xyzw, angular_velocity_radps, linear_acceleration_mps2)
        except ValueError as exc:       # an unusable sample counts as no sample: hold, or fail safe
            self._reject("ahrs.Solution", f"{exc}; sample ignored")
            return self._hold(time_s)
        if pending:
            self._pressure_s = time_s
        self._ahrs_s = time_s
        self.esc_problems = self.escs.problems(time_s)
        self._last = self._command(state)
        return self._last

    # ------------------------------------------------------------------ status
    def stale_sensors(self) -> list[str]:
        """Sensors silent for more than ``sensor_timeout_s`` of simulated time."""
        if self.now_s is None:
            return []
        timeout = self.config.sensor_timeout_s
        seen = {"ahrs": self._ahrs_s, "depth": self._pressure_s}
        return [name for name, t in seen.items() if self.now_s - (t if t is not None else self._start_s) > timeout]

    @property
    def health(self) -> Health:
        """ERROR while a sensor is silent, WARNING while an ESC is in trouble, else OK."""
        if self.stale_sensors():
            return Health.ERROR
        return Health.WARNING if self.esc_problems else Health.OK

    # ------------------------------------------------------------------ internals
    def _advance(self, t_s: float | None) -> None:
        if t_s is None:
            return
        self.now_s = t_s if self.now_s is None else max(self.now_s, t_s)
        if self._start_s is None:
            self._start_s = t_s

    def _set_mode(self, mode: Mode) -> None:
        if mode != self.mode:
            stale = self.stale_sensors()
            level = logging.WARNING if mode == Mode.FAILSAFE else logging.INFO
            reason = f" (silent: {', '.join(stale)})" if stale else ""
            log.log(level, "t=%.3f s: mode %s -> %s%s", self.now_s or 0.0, self.mode.name, mode.name, reason)
            self.mode = mode

    def _reject(self, message: str, reason: str) -> None:
        self.rejected[message] += 1
        count = self.rejected[message]
        if count == 1 or count % 100 == 0:
            log.warning("%s (%d so far): %s", message, count, reason)

    def _hold(self, t_s: float) -> Command:
        """The command for a sample that could not be used: the last one, or zero in failsafe."""
        if self.stale_sensors() or self._last is None:
            self._set_mode(Mode.FAILSAFE if self.stale_sensors() else self.mode)
            return Command.zero(t_s, self.mode)
        return dataclasses.replace(self._last, time_s=t_s)

    def _command(self, state: State) -> Command:
        t = state.time_s
        if self.stale_sensors() or not math.isfinite(state.x[0]):
            self._set_mode(Mode.FAILSAFE)
            return Command.zero(t, Mode.FAILSAFE)
        if self.setpoint is None or not self.setpoint.armed:
            self._set_mode(Mode.DISARMED)
            return Command.zero(t, Mode.DISARMED)
        if self.mode != Mode.ACTIVE:
            for i, axis in enumerate(AXES):
                if axis in self.reference_models:
                    self.reference_models[axis].reset(state.x[i])
            self._set_mode(Mode.ACTIVE)
        targets = self.setpoint.references()
        wrench = [self.laws[axis](state.x[i], state.x_dot[i], state.x_ddot[i], self._reference(axis, targets[i], t))
                  for i, axis in enumerate(AXES)]
        allocation = self.allocator.allocate(wrench)
        if allocation.saturation != self.saturation:
            log.info("t=%.3f s: saturation %s -> %s", t, self.saturation.name, allocation.saturation.name)
            self.saturation = allocation.saturation
        raw = self.curve.raw(allocation.thrust)
        return Command(t, raw, allocation.wrench, allocation.thrust, allocation.saturation, Mode.ACTIVE)

    def _reference(self, axis: str, target: float, t_s: float) -> Reference:
        model = self.reference_models.get(axis)
        return model.update(t_s, target) if model is not None else Reference(target)
