"""The reference-profile pilot: depth, roll, pitch, yaw and gripper references from a table.

For step responses and regressions (the paper's Figs. of depth and yaw steps): the
references of ``[profile]`` (bench/scenario/profile.py) are sent as they are, by default
as steps; no planar guidance, no grasp logic.  Stage 1 while following the points,
stage 2 from the last point on (the built-in bound checks the run got there).
"""
from __future__ import annotations

import bisect

from ..scenario.loader import PROFILE_LAST_STAGE, Scenario
from ..scenario.profile import REFERENCES
from .base import Setpoint, View


class ProfilePilot:
    """``update(view)`` returns the references of the profile at ``view.t`` (step or linear)."""

    try_number = 0              # what the master and the telemetry read of any pilot
    tries_at_capture = 0
    finished_at_s = None        # a profile lasts the run's duration

    def __init__(self, scenario: Scenario):
        profile = scenario.profile
        start = {"depth_m": scenario.start.depth_m, "roll_rad": 0.0, "pitch_rad": 0.0,
                 "yaw_rad": scenario.start.yaw_rad, "gripper_close": False}
        self.linear = profile.interpolation == "linear"
        self.times = [p.time_s for p in profile.points]
        #: every reference at every point, a missing one carried over from the point before
        self.values: list[dict[str, float]] = []
        previous = start
        for point in profile.points:
            previous = {k: previous[k] if getattr(point, k) is None else getattr(point, k) for k in REFERENCES}
            self.values.append(previous)
        self.before = start
        self.stage = 1

    def _at(self, t: float) -> dict[str, float]:
        i = bisect.bisect_right(self.times, t) - 1          # the last point at or before t
        if i < 0:
            return self.before
        if not self.linear or i + 1 >= len(self.times):
            return self.values[i]
        a = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        now, then = self.values[i], self.values[i + 1]
        out = {k: now[k] + a * (then[k] - now[k]) for k in REFERENCES if k != "gripper_close"}
        return {**out, "gripper_close": now["gripper_close"]}

    def update(self, v: View) -> Setpoint:
        if v.t >= self.times[-1]:
            self.stage = PROFILE_LAST_STAGE
        r = self._at(v.t)
        return Setpoint(r["depth_m"], r["roll_rad"], r["pitch_rad"], r["yaw_rad"], bool(r["gripper_close"]))
