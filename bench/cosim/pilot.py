"""The scripted pilot: the four stages of the paper's procedure (Section 5.1).

The pilot sees what a pilot at the pool side sees (the robot's true position
from camera and sonar, whether the object is in the gripper) and commands what
the paper's pilot commanded: depth, roll, pitch and yaw references and the
gripper.  Planar motion is drone-style: the pilot tilts the robot (roll and
pitch references) so that the thrust of the depth loop pushes it sideways.

Stages: 1 descend and approach the object; 2 grasp, retrying after a miss;
3 take off to several depths while turning with yaw references, carrying the
object; 4 carry it to the release point and open the gripper.
"""
from __future__ import annotations

import math
from typing import NamedTuple
from enum import Enum, auto

import numpy as np

from ..scenario.loader import Scenario


class Setpoint(NamedTuple):
    """What the pilot station sends (udrobot.PilotSetpoint)."""

    depth_m: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    gripper_close: bool
    armed: bool = True


class View(NamedTuple):
    """What the pilot sees at time t (made once per step: a named tuple, cheap to build)."""

    t: float
    x_m: float
    y_m: float
    depth_m: float
    yaw_rad: float
    roll_rad: float
    pitch_rad: float
    gripper_x_m: float          # where the camera shows the gripper
    gripper_y_m: float
    gripper_pos: float          # 0 open .. 1 closed
    holding: bool               # the object is in the gripper


class Phase(Enum):
    APPROACH = auto()     # stage 1, at approach depth, move over the object
    DESCEND = auto()      # stage 1, down to the object
    CLOSE = auto()        # stage 2, close and look
    BACK_OFF = auto()     # stage 2, missed: open, rise, aim again
    TAKE_OFF = auto()     # stage 3
    CARRY = auto()        # stage 4, move to the release point
    RELEASE = auto()      # stage 4, open and watch
    DONE = auto()

STAGE = {Phase.APPROACH: 1, Phase.DESCEND: 1, Phase.CLOSE: 2, Phase.BACK_OFF: 2,
         Phase.TAKE_OFF: 3, Phase.CARRY: 4, Phase.RELEASE: 4, Phase.DONE: 4}


def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


class ScriptedPilot:
    """Deterministic pilot; ``update(view)`` once per step returns the setpoint."""

    VIEW_TAU_S = 1.0        # how the pilot's eye smooths the robot's speed on the sonar (s)
    STICK_TAU_S = 1.0       # how smoothly the pilot moves the roll/pitch stick (s)
    MIN_EFFECT = 0.05       # N/rad: below this a tilt does not move the robot; the pilot does not try
    LEVEL_TOL_RAD = 0.04    # the pilot closes the gripper only with the robot about level
    SETTLE_S = 3.0          # how long the pilot waits for the robot to be steady
    POSITION_TOL_M = 0.04   # horizontal aim tolerance before going down
    DEPTH_TOL_M = 0.06
    RETRY_AIM_FACTOR = 0.5  # after a miss the pilot re-aims by what the gripper camera showed of it

    def __init__(self, scenario: Scenario, gripper_z_m: float, planar_effectiveness, rng: np.random.Generator,
                 gripper_time_s: float):
        """``planar_effectiveness(holding) -> (N/rad for pitch -> x_body, N/rad for roll -> y_body)``."""
        self.s = scenario
        self.p = scenario.pilot
        self.rng = rng
        self.effectiveness = planar_effectiveness
        self.gripper_time_s = gripper_time_s
        obj = scenario.object
        floor = scenario.floor_depth_m
        self.object_xy = (obj.x_m, obj.y_m)
        #: depth of the body origin that puts the gripper at the object's grasp point
        self.grasp_depth_m = floor - obj.height_m / 2 - obj.hang_m - gripper_z_m
        #: how close to the aim the pilot brings the gripper before closing it: within what it can catch
        self.grasp_tol_m = min(self.POSITION_TOL_M, obj.capture_radius_m)
        self.phase = Phase.APPROACH
        self.phase_start = 0.0
        self.try_number = 0
        self.tries_at_capture = 0
        self.aim = self._new_aim()
        self.hold_xy = self.object_xy
        self.carry_index = 0
        self.yaw_ref = scenario.start.yaw_rad
        self.depth_ref = self.p.approach_depth_m      # where the pilot wants the robot
        self.depth_cmd = scenario.start.depth_m       # what the pilot sends: ramps toward depth_ref
        self._t_last: float | None = None
        self.close = False
        self._steady_since: float | None = None
        self._last_xy = (scenario.start.x_m, scenario.start.y_m)
        self._vxy = (0.0, 0.0)
        self._roll = self._pitch = 0.0

    # -------------------------------------------------------------- helpers
    @property
    def stage(self) -> int:
        return STAGE[self.phase]

    def _new_aim(self) -> tuple[float, float]:
        """Where the pilot aims the gripper: the object, with an error of ``aim_error_m`` (1 sigma)
        at the first try, RETRY_AIM_FACTOR of it after a miss."""
        sigma = self.p.aim_error_m * (self.RETRY_AIM_FACTOR if self.try_number > 1 else 1.0)
        dx, dy = self.rng.normal(0.0, sigma, 2)
        return self.object_xy[0] + dx, self.object_xy[1] + dy

    def _goto(self, phase: Phase, t: float) -> None:
        self.phase, self.phase_start, self._steady_since = phase, t, None

    def _steady(self, v: View, target_xy, tol_xy: float, gripper: bool = False) -> bool:
        """True once the robot (or, ``gripper``, its gripper, with the robot level) has been within
        tolerance for SETTLE_S."""
        x, y = (v.gripper_x_m, v.gripper_y_m) if gripper else (v.x_m, v.y_m)
        level = not gripper or max(abs(v.roll_rad), abs(v.pitch_rad)) < self.LEVEL_TOL_RAD
        ok = (level and math.hypot(x - target_xy[0], y - target_xy[1]) < tol_xy
              and self.depth_cmd == self.depth_ref and abs(v.depth_m - self.depth_ref) < self.DEPTH_TOL_M)
        if not ok:
            self._steady_since = None
            return False
        if self._steady_since is None:
            self._steady_since = v.t
        return v.t - self._steady_since >= self.SETTLE_S

    def _tilt(self, v: View, target_xy, dt: float) -> tuple[float, float]:
        """Planar guidance as a pilot flies it: PD on the horizontal error in {n} (the velocity seen
        on the sonar: a low-passed derivative of the position), turned into roll and pitch
        references through what a tilt buys, and moved smoothly (the stick has a time constant)."""
        if dt > 0:
            a = dt / (self.VIEW_TAU_S + dt)
            (vx, vy), (x0, y0) = self._vxy, self._last_xy
            self._vxy = (vx + a * ((v.x_m - x0) / dt - vx), vy + a * ((v.y_m - y0) / dt - vy))
        self._last_xy = (v.x_m, v.y_m)
        kp, kd = 0.8 * self.p.horizontal_gain, 4.0 * self.p.horizontal_gain   # N/m, N s/m
        fx = kp * (target_xy[0] - v.x_m) - kd * self._vxy[0]
        fy = kp * (target_xy[1] - v.y_m) - kd * self._vxy[1]
        c, s = math.cos(v.yaw_rad), math.sin(v.yaw_rad)
        fxb, fyb = c * fx + s * fy, -s * fx + c * fy          # the wanted force in {b}
        g_pitch, g_roll = self.effectiveness(v.holding)
        lim = self.p.max_tilt_rad
        want_pitch = _clip(fxb / g_pitch, lim) if abs(g_pitch) > self.MIN_EFFECT else 0.0
        want_roll = _clip(fyb / g_roll, lim) if abs(g_roll) > self.MIN_EFFECT else 0.0
        b = dt / (self.STICK_TAU_S + dt) if dt > 0 else 1.0
        self._roll += b * (want_roll - self._roll)
        self._pitch += b * (want_pitch - self._pitch)
        return self._roll, self._pitch

    # -------------------------------------------------------------- the script
    def update(self, v: View) -> Setpoint:
        t, p = v.t, self.p
        target = self.hold_xy
        if self.phase is Phase.APPROACH:
            self.depth_ref, target = p.approach_depth_m, self.aim
            if self._steady(v, target, self.POSITION_TOL_M):
                self.try_number = max(self.try_number, 1)
                self.depth_ref = self.grasp_depth_m
                self._goto(Phase.DESCEND, t)
        elif self.phase is Phase.DESCEND:
            self.depth_ref, target = self.grasp_depth_m, self.aim
            if self._steady(v, target, self.grasp_tol_m, gripper=True) or t - self.phase_start > 60.0:
                self.close = True
                self._goto(Phase.CLOSE, t)
        elif self.phase is Phase.CLOSE:
            target = self.aim
            if t - self.phase_start >= self.gripper_time_s + 1.0:
                if v.holding:
                    self.tries_at_capture = self.try_number
                    self.hold_xy = (v.x_m, v.y_m)
                    self._goto(Phase.TAKE_OFF, t)
                elif self.try_number >= p.max_tries:
                    self.close = False
                    self.hold_xy = (v.x_m, v.y_m)
                    self._goto(Phase.TAKE_OFF, t)
                else:
                    self.close = False
                    self.depth_ref = self.grasp_depth_m - 0.3
                    self._goto(Phase.BACK_OFF, t)
        elif self.phase is Phase.BACK_OFF:
            target = self.aim
            if t - self.phase_start > 6.0:
                self.try_number += 1
                self.aim = self._new_aim()
                self.depth_ref = self.grasp_depth_m
                self._goto(Phase.DESCEND, t)
        elif self.phase is Phase.TAKE_OFF:
            n = len(p.carry_depths_m)
            self.carry_index = min(int((t - self.phase_start) // p.carry_hold_s), n)
            if self.carry_index >= n:
                self._goto(Phase.CARRY, t)
            else:
                self.depth_ref = p.carry_depths_m[self.carry_index]
                if p.carry_yaws_rad:
                    self.yaw_ref = p.carry_yaws_rad[self.carry_index % len(p.carry_yaws_rad)]
        elif self.phase is Phase.CARRY:
            self.depth_ref = p.release_depth_m
            target = self.hold_xy = (p.release_x_m, p.release_y_m)
            if (self._steady(v, target, max(self.POSITION_TOL_M, p.release_radius_m / 3))
                    or t - self.phase_start > 150.0):
                self.close = False
                self.hold_xy = (v.x_m, v.y_m)
                self._goto(Phase.RELEASE, t)
        elif self.phase is Phase.RELEASE:
            if t - self.phase_start > 10.0:
                self._goto(Phase.DONE, t)
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        roll, pitch = self._tilt(v, target, dt)
        step = p.depth_rate_mps * dt                  # the joystick moves the depth target at a rate
        self.depth_cmd = min(max(self.depth_ref, self.depth_cmd - step), self.depth_cmd + step)
        return Setpoint(self.depth_cmd, roll, pitch, self.yaw_ref, self.close)
