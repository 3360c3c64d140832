"""The scripted pilot: a teleoperation pilot flying the four stages of the paper's procedure (Section 5.1).

The pilot sees what a pilot at the pool side sees (the robot's position on the camera and
the sonar, whether the object is in the gripper) and commands what the paper's pilot
commanded: depth, roll, pitch and yaw references and the gripper.  Planar motion is
drone-style: the pilot tilts the robot (roll and pitch references) so that the thrust of
the depth loop pushes it sideways.  The depth reference moves as a joystick moves it: a
change is a step for the depth loop, and the pilot re-commands when he sees an overshoot
(:mod:`bench.pilot.stick`).

Stages: 1 dive to the approach depth, search the object with the camera and the sonar
(:mod:`bench.pilot.search`), line up over it and go down; 2 close, look, and after a
miss back off and aim again (the aim error shrinks with what the camera showed of the
miss: the number of tries follows from the aim error against what the gripper can catch);
3 take off to several depths while turning with yaw references, carrying the object; 4
carry it to the release point and open the gripper.  Every number is a ``[pilot]`` key
(bench/scenario/pilot.py); the pilot's random draws (aim, sonar) come from streams of
their own, derived from the scenario's seed.
"""
from __future__ import annotations

import math
from enum import Enum, auto

import numpy as np

from ..scenario.loader import Scenario
from .base import Setpoint, View
from .search import Eyes
from .stick import DepthStick

#: Keys of the pilot's own random streams, ``np.random.default_rng([seed, KEY])``: the aim and
#: the sonar draw apart, so that a sonar scan more or less never moves an aim (and nothing else's).
AIM_STREAM, SONAR_STREAM = 0x50494C41, 0x50494C53


class Phase(Enum):
    DIVE = auto()         # stage 1, down to the approach depth
    SEARCH = auto()       # stage 1, camera, sonar scans, fly to the fix
    APPROACH = auto()     # stage 1 (2 after a miss), line up over the aim
    DESCEND = auto()      # stage 1 (2 after a miss), down onto the object
    CLOSE = auto()        # stage 2, close and look
    BACK_OFF = auto()     # stage 2, missed: open, rise, pause
    TAKE_OFF = auto()     # stage 3
    CARRY = auto()        # stage 4, move to the release point
    RELEASE = auto()      # stage 4, open and watch
    DONE = auto()


STAGE = {Phase.DIVE: 1, Phase.SEARCH: 1, Phase.APPROACH: 1, Phase.DESCEND: 1, Phase.CLOSE: 2, Phase.BACK_OFF: 2,
         Phase.TAKE_OFF: 3, Phase.CARRY: 4, Phase.RELEASE: 4, Phase.DONE: 4}


def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


class ScriptedPilot:
    """Deterministic pilot; ``update(view)`` once per step returns the setpoint."""

    MIN_EFFECT = 0.05       # N/rad: below this a tilt does not move the robot; the pilot does not try
    KP, KD = 0.8, 4.0       # N/m, N s/m: the pilot's planar guidance at horizontal_gain 1
    STUCK_MPS = 0.01        # m/s: slower than this on the sonar, the robot is not moving (the trim then grows)

    def __init__(self, scenario: Scenario, gripper_z_m: float, planar_effectiveness, gripper_time_s: float):
        """``planar_effectiveness(holding) -> (N/rad for pitch -> x_body, N/rad for roll -> y_body)``."""
        self.s = scenario
        self.p = p = scenario.pilot
        seed = scenario.info.seed
        self.rng = np.random.default_rng([seed, AIM_STREAM])
        self.effectiveness = planar_effectiveness
        self.gripper_time_s = gripper_time_s
        obj = scenario.object
        floor = scenario.floor_depth_m
        self.object_xy = (obj.x_m, obj.y_m)
        self.eyes = Eyes(p, self.object_xy, floor - obj.height_m, np.random.default_rng([seed, SONAR_STREAM]))
        #: depth of the body origin that puts the gripper at the object's grasp point
        self.grasp_depth_m = floor - obj.height_m / 2 - obj.hang_m - gripper_z_m
        #: how close to the aim the pilot brings the gripper before closing it: well within what it can catch
        self.grasp_tol_m = min(p.position_tol_m, obj.capture_radius_m / 2)
        self.phase = Phase.DIVE
        self.phase_start = 0.0
        self.try_number = 0
        self.tries_at_capture = 0
        self.aim = self.object_xy
        self.aim_depth_m = p.approach_depth_m        # where the pilot lines up from
        self.hold_xy = (scenario.start.x_m, scenario.start.y_m)
        self.fix: tuple[float, float] | None = None   # the last sonar fix, while flying to it
        self._scan_from: float | None = None           # when the sonar scan under way began
        self.search_s: float | None = None             # how long the search took, once found
        self.carry_index = 0
        self.carry_hold_s = p.carry_hold_s
        self.yaw_ref = scenario.start.yaw_rad
        self.stick = DepthStick(p, scenario.start.depth_m)
        self.stick.set_goal(p.approach_depth_m)
        self._t_last: float | None = None
        self.close = False
        self._steady_since: float | None = None
        self._last_xy = self.hold_xy
        self._vxy = (0.0, 0.0)
        self._roll = self._pitch = 0.0
        self._trim_b = (0.0, 0.0)        # N in {b}: the pilot's planar trim (tilt_trim_s)

    # -------------------------------------------------------------- helpers
    @property
    def stage(self) -> int:
        if self.phase in (Phase.APPROACH, Phase.DESCEND) and self.try_number > 1:
            return 2
        return STAGE[self.phase]

    def _new_aim(self) -> tuple[float, float]:
        """Where the pilot aims the gripper: the object, with an error of ``aim_error_m`` (1 sigma per
        axis) at the first try, ``retry_aim_factor`` times the one before after each miss."""
        sigma = self.p.aim_error_m * self.p.retry_aim_factor ** max(self.try_number - 1, 0)
        dx, dy = self.rng.normal(0.0, sigma, 2)
        return self.object_xy[0] + dx, self.object_xy[1] + dy

    def _goto(self, phase: Phase, t: float) -> None:
        self.phase, self.phase_start, self._steady_since = phase, t, None

    def _steady(self, v: View, target_xy, tol_xy: float | None, gripper: bool = False) -> bool:
        """True once the robot (or, ``gripper``, its gripper, with the robot level and at the depth the
        fingers catch in) has been within tolerance (``tol_xy`` None: depth only) for ``settle_s``."""
        p = self.p
        x, y = (v.gripper_x_m, v.gripper_y_m) if gripper else (v.x_m, v.y_m)
        level = not gripper or max(abs(v.roll_rad), abs(v.pitch_rad)) < p.level_tol_rad
        near = tol_xy is None or math.hypot(x - target_xy[0], y - target_xy[1]) < tol_xy
        depth_tol = min(p.depth_tol_m, self.grasp_tol_m) if gripper else p.depth_tol_m
        ok = level and near and self.stick.settled and abs(v.depth_m - self.stick.target) < depth_tol
        if not ok:
            self._steady_since = None
            return False
        if self._steady_since is None:
            self._steady_since = v.t
        return v.t - self._steady_since >= p.settle_s

    def _tilt(self, v: View, target_xy, dt: float) -> tuple[float, float]:
        """Planar guidance as a pilot flies it: PD on the horizontal error (the velocity seen on the
        sonar: a low-passed derivative of the position), plus the stick he holds over when the robot
        does not move (while slower than ``STUCK_MPS``, the error's integral over ``tilt_trim_s``, in
        {b}: the robot's own roll or pitch offset eats a small tilt), turned into roll and pitch
        references through what a tilt buys, and moved smoothly (the stick has a time constant)."""
        p = self.p
        if dt > 0:
            a = dt / (p.view_tau_s + dt)
            (vx, vy), (x0, y0) = self._vxy, self._last_xy
            self._vxy = (vx + a * ((v.x_m - x0) / dt - vx), vy + a * ((v.y_m - y0) / dt - vy))
        self._last_xy = (v.x_m, v.y_m)
        kp, kd = self.KP * p.horizontal_gain, self.KD * p.horizontal_gain   # N/m, N s/m
        ex, ey = target_xy[0] - v.x_m, target_xy[1] - v.y_m
        c, s = math.cos(v.yaw_rad), math.sin(v.yaw_rad)
        exb, eyb = c * ex + s * ey, -s * ex + c * ey          # the error in {b}
        vxb, vyb = c * self._vxy[0] + s * self._vxy[1], -s * self._vxy[0] + c * self._vxy[1]
        g_pitch, g_roll = self.effectiveness(v.holding)
        lim = p.max_tilt_rad
        fxb = kp * exb - kd * vxb + self._trim_b[0]            # the wanted force in {b} (N)
        fyb = kp * eyb - kd * vyb + self._trim_b[1]
        if p.tilt_trim_s > 0 and dt > 0 and math.hypot(vxb, vyb) < self.STUCK_MPS:
            # the stick held over against a tilt that does not move the robot (its own roll or pitch offset):
            # while it does not move and the stick is not at its limit, the error's integral in {b} (N)
            tx, ty = self._trim_b
            if abs(fxb) < lim * abs(g_pitch):
                tx += kp * exb * dt / p.tilt_trim_s
            if abs(fyb) < lim * abs(g_roll):
                ty += kp * eyb * dt / p.tilt_trim_s
            self._trim_b = (tx, ty)
        want_pitch = _clip(fxb / g_pitch, lim) if abs(g_pitch) > self.MIN_EFFECT else 0.0
        want_roll = _clip(fyb / g_roll, lim) if abs(g_roll) > self.MIN_EFFECT else 0.0
        b = dt / (p.stick_tau_s + dt) if dt > 0 else 1.0
        self._roll += b * (want_roll - self._roll)
        self._pitch += b * (want_pitch - self._pitch)
        return self._roll, self._pitch

    @property
    def finished_at_s(self) -> float | None:
        """When the procedure was over (the object released and watched), None until then."""
        return self.phase_start if self.phase is Phase.DONE else None

    # -------------------------------------------------------------- the script
    def update(self, v: View) -> Setpoint:
        t = v.t
        target = getattr(self, "_" + self.phase.name.lower())(v)      # the phase's step of the script
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        roll, pitch = self._tilt(v, target, dt)
        depth = self.stick.update(t, v.depth_m, dt)
        return Setpoint(depth, roll, pitch, self.yaw_ref, self.close)

    def _dive(self, v: View):
        """Stage 1: down to the approach depth, holding the start position; the search begins on arrival."""
        if self.stick.settled and abs(v.depth_m - self.stick.target) < self.p.depth_tol_m:
            self.hold_xy = (v.x_m, v.y_m)
            self._goto(Phase.SEARCH, v.t)
        return self.hold_xy

    def _search(self, v: View):
        """Stage 1: the camera shows the object, or a sonar scan (hovering) and a flight to its fix."""
        if self.eyes.sees(v.x_m, v.y_m, v.depth_m):
            self.search_s = v.t - self.phase_start
            self.try_number = 1
            self.aim = self._new_aim()
            self._goto(Phase.APPROACH, v.t)
            return self.aim
        if self.fix is None:                                   # scanning, hovering where the scan began
            if self._scan_from is None:
                self._scan_from = v.t
            if v.t - self._scan_from >= self.p.sonar_sweep_s:
                self.fix, self._scan_from = self.eyes.sonar_fix(v.x_m, v.y_m), None
            return self.hold_xy
        if math.hypot(v.x_m - self.fix[0], v.y_m - self.fix[1]) < self.p.position_tol_m:
            self.fix, self.hold_xy = None, (v.x_m, v.y_m)      # there, and not in view: scan again
            return self.hold_xy
        return self.fix

    def _approach(self, v: View):
        """Line up over the aim at the aiming depth (the approach depth, or backed off after a miss)."""
        self.stick.set_goal(self.aim_depth_m)
        if self._steady(v, self.aim, self.p.position_tol_m) or v.t - self.phase_start > self.p.approach_timeout_s:
            self.stick.set_goal(self.grasp_depth_m, self.p.grasp_descent_rate_mps)
            self._goto(Phase.DESCEND, v.t)
        return self.aim

    def _descend(self, v: View):
        """Down onto the object, slowly; close with the gripper over the aim, the robot level."""
        lined_up = self._steady(v, self.aim, self.grasp_tol_m, gripper=True)
        if lined_up or v.t - self.phase_start > self.p.descend_timeout_s:
            self.close = True
            self._goto(Phase.CLOSE, v.t)
        return self.aim

    def _close(self, v: View):
        """Stage 2: the fingers close, the pilot looks: held, missed (back off), or given up."""
        p = self.p
        if v.t - self.phase_start >= self.gripper_time_s + p.inspect_s:
            if v.holding:
                self.tries_at_capture = self.try_number
                self.hold_xy = (v.x_m, v.y_m)
                self._start_take_off(v.t)
            elif self.try_number >= p.max_tries:
                self.close = False
                self.hold_xy = (v.x_m, v.y_m)
                self._start_take_off(v.t)
            else:
                self.close = False
                self.aim_depth_m = max(self.grasp_depth_m - p.back_off_m, 0.0)
                self.stick.set_goal(self.aim_depth_m)
                self._goto(Phase.BACK_OFF, v.t)
        return self.aim

    def _back_off(self, v: View):
        """Missed: risen, the pilot pauses, then aims again, closer (what the camera showed of the miss)."""
        if v.t - self.phase_start >= self.p.retry_pause_s:
            self.try_number += 1
            self.aim = self._new_aim()
            self._goto(Phase.APPROACH, v.t)
        return self.aim

    def _start_take_off(self, t: float) -> None:
        """Stage 3: the holds of the carry depths, shared out of the time the pilot has left."""
        p, n = self.p, len(self.p.carry_depths_m)
        if p.release_at_s is not None:
            self.carry_hold_s = max(p.carry_hold_min_s, (p.release_at_s - p.carry_allow_s - t) / n)
        self._goto(Phase.TAKE_OFF, t)

    def _take_off(self, v: View):
        p = self.p
        n = len(p.carry_depths_m)
        self.carry_index = min(int((v.t - self.phase_start) // self.carry_hold_s), n)
        if self.carry_index >= n:
            self._goto(Phase.CARRY, v.t)
        else:
            self.stick.set_goal(p.carry_depths_m[self.carry_index])
            if p.carry_yaws_rad:
                self.yaw_ref = p.carry_yaws_rad[self.carry_index % len(p.carry_yaws_rad)]
        return self.hold_xy

    def _carry(self, v: View):
        """Stage 4: to the release point; open there, steady, once the planned time has come."""
        p = self.p
        self.stick.set_goal(p.release_depth_m)
        self.hold_xy = (p.release_x_m, p.release_y_m)
        steady = self._steady(v, self.hold_xy, max(p.position_tol_m, p.release_radius_m / 3))
        due = p.release_at_s is None or v.t >= p.release_at_s
        if (steady and due) or v.t - self.phase_start > p.carry_timeout_s:
            self.close = False
            self.hold_xy = (v.x_m, v.y_m)
            self._goto(Phase.RELEASE, v.t)
        return self.hold_xy

    def _release(self, v: View):
        if v.t - self.phase_start > self.p.release_watch_s:
            self._goto(Phase.DONE, v.t)
        return self.hold_xy

    def _done(self, v: View):
        return self.hold_xy
