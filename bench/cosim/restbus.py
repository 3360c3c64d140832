"""The restbus: every node of the robot except the controller, emulated on simulated time.

Four ESCs (or, in real-ESC mode, the rotor speeds that real ESCs report), the
gripper board, the AHRS and the depth sensor, and the pilot station.  Each
step the master calls :meth:`publish` (setpoint, depth, AHRS sample, then the
status traffic), :meth:`step` for the ESC and gripper physics and
:meth:`handle` for what arrives (``step`` first while the controller computes,
see :mod:`bench.cosim.master`), then :meth:`row` for the telemetry.  Fault seams (``rpm_override``,
``esc_error_rate``, ``sensor_mode``, ``sensor_bias``, ``gripper_fail_close``)
are set by :class:`bench.cosim.faults.FaultInjector`.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..canbus import codec, ids
from ..devices.base import RateClock
from ..devices.esc import EscModel, EscTelemetry
from ..devices.gripper import GripperModel
from ..devices.sensors import DepthSensorModel, ImuAhrsModel
from ..canbus.attitude import euler_from_quaternion_xyzw
from ..fmu import INDEX
from ..params import RobotParameters
from ..scenario.loader import Scenario
from .pilot import Setpoint

D = ids.DataTypeId
I_PHI, I_THETA, I_PSI, I_P, I_Q, I_R = (INDEX[n] for n in ("phi", "theta", "psi", "p", "q", "r"))
I_FX, I_FY, I_FZ, I_PRESSURE, I_CONTACT = (INDEX[n] for n in ("f_x", "f_y", "f_z", "pressure", "contact"))
I_THRUST = tuple(INDEX[f"thrust{i}"] for i in range(1, 5))


def _is_status(out) -> bool:
    return codec.get_dronecan_data_type(out.payload).default_dtid == D.NODE_STATUS


def _readout(solution) -> tuple[float, ...]:
    """What the AHRS said, as the controller decodes it: Euler angles, rates, specific force."""
    return (*euler_from_quaternion_xyzw(codec.values(solution.orientation_xyzw)),
            *codec.values(solution.angular_velocity), *codec.values(solution.linear_acceleration))


def planar_effectiveness(plant: Mapping[str, float], obj):
    """What the pilot knows of drone-style planar motion: N of horizontal force per rad of tilt.

    A tilt turns the depth loop's thrust F_Z (which balances the net buoyancy
    B - W) into a horizontal force, F_Z sin(tilt); holding a pitch angle
    against the restoring moment W BG sin(theta) takes a pitch torque that the
    tilted thrusters (X row of eq. 15) pair with a surge force
    -tan(alpha)/x_bar times that torque.  Returns ``f(holding) -> (pitch, roll)``
    gains in {b}: force along x per rad of pitch, along y per rad of roll.
    """
    g, rho = plant["g"], plant["rho"]
    net_up = (rho * plant["volume"] - plant["m"]) * g            # B - W of the robot (N)
    w_bg = plant["m"] * g * (plant["r_com_z"] - plant["r_cob_z"])
    coupling = math.tan(plant["alpha"]) / plant["x_bar"]

    def gains(holding: bool) -> tuple[float, float]:
        up, wbg = net_up, w_bg
        if holding:
            up -= obj.net_weight_N
            wbg += obj.spec.mass_kg * g * (plant["gripper_z"] + obj.spec.hang_m)
        f_z = up                                                   # thrust down that holds the depth
        return f_z - coupling * wbg, -f_z

    return gains


class Restbus:
    """The emulated nodes of the bench (see the module docstring)."""

    NODE_IDS = (*ids.ESC_NODES, ids.NodeId.GRIPPER, ids.NodeId.AHRS, ids.NodeId.DEPTH, ids.NodeId.PILOT)
    SETPOINT_RATE_HZ = 10.0      # pilot station
    ESC_STATUS_RATE_HZ = 10.0    # esc.Status of each ESC (DroneCAN ESCs report at 10-50 Hz)

    def __init__(self, scenario: Scenario, robot: RobotParameters, port, rng: np.random.Generator, *, real_esc: bool):
        self.port = port
        self.real_esc = real_esc
        esc = robot.values("esc")
        self.esc_params = esc
        self.plant = {**robot.values("plant"), **scenario.plant}
        self.escs = [EscModel(i, esc, status_rate_hz=self.ESC_STATUS_RATE_HZ) for i in range(len(ids.ESC_NODES))]
        self.esc_telemetry = EscTelemetry() if real_esc else None
        self.gripper = GripperModel(robot.values("gripper"))
        sensors = dict(robot.values("sensors"))
        scale = scenario.sensors.noise_scale
        for key in ("gyro_noise_density", "accel_noise_density", "attitude_noise", "depth_noise"):
            sensors[key] *= scale
        self.ahrs = ImuAhrsModel(sensors, rng, scenario.sensors.ahrs_rate_hz)
        self.ahrs.gyro_bias = self.ahrs.gyro_bias + np.asarray(scenario.sensors.gyro_bias_radps)
        self.depth = DepthSensorModel(sensors, rng, scenario.sensors.depth_rate_hz)
        self._actuators = [self.gripper] if real_esc else [*self.escs, self.gripper]
        self._setpoint_clock = RateClock(self.SETPOINT_RATE_HZ)
        self._pilot_status = RateClock(1.0)
        self._last_gripper_request: bool | None = None
        # fault seams
        self.rpm_override: list[float | None] = [None] * 4
        self.esc_error_rate = [0.0] * 4
        self.sensor_mode = {"ahrs": "ok", "depth": "ok"}
        self.sensor_bias = {"ahrs": 0.0, "depth": 0.0}
        self._frozen: dict[str, object] = {}
        self._error_accumulator = [0.0] * 4
        # what was last seen/sent, for the telemetry
        self.raw_command = [0, 0, 0, 0]
        self.commands_received = 0
        self.saturation = 0
        self.controller_mode = 0
        self.controller_version = ""
        self.rpm = [0.0] * 4
        self.last_ahrs = (math.nan,) * 9
        self.last_depth_m = math.nan
        self.samples_sent = 0

    # ------------------------------------------------------------------ gripper
    @property
    def gripper_time_s(self) -> float:
        return self.gripper.actuation_time_s

    def gripper_closed(self) -> bool:
        return self.gripper.closed

    def gripper_open_enough(self) -> bool:
        """The fingers have let go (a third of the way open)."""
        return self.gripper.position < 0.66

    def hold(self, weight_N: float) -> None:
        self.gripper.held_weight_N = weight_N

    @property
    def gripper_fail_close(self) -> bool:
        return self.gripper.fail_to_close

    @gripper_fail_close.setter
    def gripper_fail_close(self, value: bool) -> None:
        self.gripper.fail_to_close = value

    def force_gripper_open(self) -> None:
        self.gripper.open_spontaneously()

    # ------------------------------------------------------------------ publishing
    def publish(self, t: float, y, sp: Setpoint) -> int:
        """Everything due at ``t``; returns 1 if an AHRS sample went out intact (the controller will answer).

        What the controller's answer depends on goes first: the pilot setpoint, the depth
        sample, and the AHRS sample, which the controller answers at once.  The status
        traffic of the ESCs, the gripper and the pilot station follows while it computes;
        the controller reads it after its answer and uses it at the next sample, as an
        autopilot uses the latest telemetry it has when its control loop runs.
        """
        pub = self.port.publish
        if self._setpoint_clock.due(t) or sp.gripper_close != self._last_gripper_request:
            self._last_gripper_request = sp.gripper_close
            pub(ids.NodeId.PILOT, codec.message(
                D.PILOT_SETPOINT, timestamp={"usec": int(round(t * 1e6))}, depth=sp.depth_m, roll=sp.roll_rad,
                pitch=sp.pitch_rad, yaw=sp.yaw_rad, gripper=int(sp.gripper_close), armed=sp.armed), ids.PRIORITY_MEDIUM)
        sampled = self._publish_sensors(t, y)
        if self._pilot_status.due(t):
            pub(ids.NodeId.PILOT, codec.message(D.NODE_STATUS, uptime_sec=int(t), health=0, mode=0), ids.PRIORITY_LOW)
        for device in self._actuators:
            for out in device.messages(t):
                pub(device.node_id, out.payload, out.priority)
        return sampled

    def _publish_sensors(self, t: float, y) -> int:
        """The depth sample, then the AHRS sample (last: the controller answers it)."""
        pub = self.port.publish
        self.depth.set_truth(y[I_PRESSURE] + self.sensor_bias["depth"])
        for out in self._sensor("depth", self.depth.messages(t), t):
            if not _is_status(out):
                self.last_depth_m = (out.payload.static_pressure - self.plant["p_atm"]) / (self.plant["rho"] * self.plant["g"])
            pub(ids.NodeId.DEPTH, out.payload, out.priority)
        bias = self.sensor_bias["ahrs"]
        self.ahrs.set_truth((y[I_PHI], y[I_THETA], y[I_PSI]), (y[I_P] + bias, y[I_Q] + bias, y[I_R] + bias),
                            (y[I_FX], y[I_FY], y[I_FZ]))
        sampled = 0
        for out in self._sensor("ahrs", self.ahrs.messages(t), t):
            intact = pub(ids.NodeId.AHRS, out.payload, out.priority)
            if not _is_status(out):
                self.last_ahrs = _readout(out.payload)
                self.samples_sent += intact
                sampled = int(intact)
        return sampled

    def _sensor(self, name: str, outgoing: list, t: float) -> list:
        """A sensor's messages according to its fault mode: as they are, frozen (same values, new
        timestamp), or none at all (dropout: NodeStatus too)."""
        mode = self.sensor_mode[name]
        if mode == "dropout":
            return []
        if mode == "freeze" and name in self._frozen:
            frozen = self._frozen[name]
            if hasattr(frozen.payload, "timestamp"):
                frozen.payload.timestamp.usec = int(round(t * 1e6))
            return [frozen if not _is_status(o) else o for o in outgoing]
        for o in outgoing:
            if not _is_status(o):
                self._frozen[name] = o
        return sorted(outgoing, key=lambda o: not _is_status(o))   # the data message last

    # ------------------------------------------------------------------ receiving
    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        """Act on a transfer from the bus; True when it is the controller's esc.RawCommand (lockstep barrier)."""
        dtid = transfer.data_type_id
        if dtid == D.ESC_RAW_COMMAND:
            cmd = codec.values(transfer.payload.cmd)
            self.raw_command = cmd[:4] + [0] * max(0, 4 - len(cmd))
            self.commands_received += 1
            if not self.real_esc:
                for esc in self.escs:
                    esc.handle(transfer, t)
            return transfer.source_node_id == ids.NodeId.CONTROLLER
        if dtid == D.CONTROLLER_STATUS:
            self.saturation = int(transfer.payload.saturation)
            self.controller_mode = int(transfer.payload.mode)
        elif dtid == D.ESC_STATUS and self.esc_telemetry is not None:
            self.esc_telemetry.handle(transfer, t)
        else:
            self.gripper.handle(transfer, t)
        return False

    # ------------------------------------------------------------------ physics
    def step(self, t: float, h: float) -> list[float]:
        """Rotor speeds (rpm) to apply over [t, t + h]."""
        if self.real_esc:
            rpm = list(self.esc_telemetry.rpm)
        else:
            rpm = [esc.step(t, h) for esc in self.escs]
        for i, override in enumerate(self.rpm_override):
            if override is not None:
                rpm[i] = override
                if not self.real_esc:
                    self.escs[i].rpm = override
            if self.esc_error_rate[i] and not self.real_esc:
                self._error_accumulator[i] += self.esc_error_rate[i] * h
                whole = int(self._error_accumulator[i])
                self.escs[i].error_count += whole
                self._error_accumulator[i] -= whole
        self.gripper.step(t, h)
        self.rpm = rpm
        return rpm

    # ------------------------------------------------------------------ telemetry
    def row(self, t: float, y, sp: Setpoint, stage: int, try_number: int, obj) -> list[float]:
        """The telemetry row of the step at ``t``: y(t), the pilot's stage and setpoint, the
        samples sent, the answer received, and the ESC, gripper and object state after the step."""
        a = self.last_ahrs
        return [t, stage, try_number, sp.depth_m, sp.roll_rad, sp.pitch_rad, sp.yaw_rad, int(sp.gripper_close),
                y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10], y[11], y[2], self.last_depth_m,
                a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8],
                *self.raw_command, *self.rpm,
                *(y[i] for i in I_THRUST),
                self.gripper.position, int(obj.held), obj.spec.mass_kg if obj.held else 0.0, *obj.position,
                int(y[I_CONTACT] > 0.5), self.saturation, self.controller_mode]

    def counters(self) -> dict:
        return {"frames_sent": self.port.frames_sent, "frames_received": self.port.frames_received,
                "samples_sent": self.samples_sent, "commands_received": self.commands_received,
                "receive_errors": dict(self.port.errors)}
