"""The pilot's depth stick: the reference he sends, and what he does when he sees an overshoot.

The script (:mod:`bench.pilot.scripted`) sets a *goal* depth; the stick moves the sent
reference toward it at ``[pilot].depth_rate_mps`` (fast: a change of 0.5 m is a step for
the depth loop), or at a given slower rate (onto the object).  After a change of at least
``overshoot_min_step_m`` the pilot watches the depth: once the stick has reached the goal
and the robot has passed it by more than ``overshoot_seen_m``, he reacts after
``reaction_time_s`` (Sec. 6.1.1: "when a change to the reference was made, the pilot
changed the value"):

* ``nudge``: the reference goes past the goal against the overshoot, by ``nudge_gain``
  times the overshoot he sees, until the overshoot has fallen below half of what he
  notices; then the stick goes back to the goal;
* ``hold``: the reference becomes the depth the robot has reached, until the next goal;
* ``none``: nothing.

One reaction per change.  And a steady offset (the robot settles away from the goal: no integral
action in the controller, an uncompensated net buoyancy, Sec. 7.1) the pilot takes out as he flies:
once the stick has been at the goal for ``settle_s`` with no overshoot watched, the part of the
offset (as he sees it: low-passed over ``settle_s``, so an oscillation about the goal averages
out) beyond ``depth_trim_seen_m`` moves a trim of the stick past the goal at the time constant
``depth_trim_s``.  The trim stays with the pilot from goal to goal (he has learnt how the robot sits);
the reference moves, the error between it and the depth stays (Sec. 6.2.1: "constant error between
the signals").  Depths in m (NED, down), times in s of simulated time.
"""
from __future__ import annotations

import math

from ..scenario.pilot import Pilot


class DepthStick:
    """``set_goal(depth)`` when the script wants another depth; ``update(t, depth, dt)`` once per step
    returns the reference to send."""

    def __init__(self, p: Pilot, start_depth_m: float):
        self.p = p
        self.goal = start_depth_m          # what the script wants (m)
        self.sent = start_depth_m          # what the stick sends (m)
        self.rate = p.depth_rate_mps       # m/s
        self.recommands: list[tuple[float, str, float]] = []   # (t, response, reference), for tests and logs
        self._watch: tuple[float, float] | None = None          # (goal, direction +1 down / -1 up)
        self._seen_at: float | None = None
        self._nudge = 0.0                  # m, added to the goal while nudging
        self._nudging = False
        self._held: float | None = None    # m, the depth held instead of the goal
        self.trim = 0.0                    # m, added to the goal: the stick held past it against an offset
        self._at_goal_since: float | None = None
        self._offset = 0.0                 # m, the steady offset the pilot sees (robot - goal, + deeper)

    @property
    def wanted(self) -> float:
        """The reference the pilot wants now (m): the target, plus his trim unless he holds a depth."""
        return self.target if self._held is not None else self.target + self.trim

    @property
    def target(self) -> float:
        """Where the pilot wants the robot now (m): the goal, nudged, or the depth he holds; the stick
        sends this plus its trim."""
        return self._held if self._held is not None else self.goal + self._nudge

    @property
    def settled(self) -> bool:
        """The stick has reached what the pilot wants."""
        return self.sent == self.wanted

    def set_goal(self, depth_m: float, rate_mps: float | None = None) -> None:
        """A new goal (the same goal again changes nothing); ``rate_mps``: slower than the stick's."""
        self.rate = self.p.depth_rate_mps if rate_mps is None else min(rate_mps, self.p.depth_rate_mps)
        if depth_m == self.goal:
            return
        change = depth_m - self.goal
        big = abs(change) >= self.p.overshoot_min_step_m and self.p.overshoot_response != "none"
        self._watch = (depth_m, math.copysign(1.0, change)) if big else None
        self.goal, self._seen_at, self._nudge, self._nudging, self._held = depth_m, None, 0.0, False, None

    def update(self, t: float, depth_m: float, dt: float) -> float:
        """The reference sent at ``t`` (m), seeing the robot at ``depth_m``; ``dt`` since the last call (s)."""
        if self._watch is not None:
            self._react(t, depth_m)
        elif self.p.depth_trim_s > 0.0 and self._held is None:
            self._trim(t, depth_m, dt)
        step = self.rate * dt
        self.sent = min(max(self.wanted, self.sent - step), self.sent + step)
        return self.sent

    def _trim(self, t: float, depth_m: float, dt: float) -> None:
        """The stick held past the goal against the steady offset the pilot sees (module docstring)."""
        p = self.p
        if self.sent != self.wanted:
            self._at_goal_since = None
            return
        if self._at_goal_since is None:
            self._at_goal_since, self._offset = t, 0.0
        # the offset he sees: what the robot shows over about settle_s (an oscillation about the goal averages out)
        self._offset += (depth_m - self.goal - self._offset) * dt / (p.settle_s + dt)     # m, + deeper
        if t - self._at_goal_since < p.settle_s:
            return
        seen = abs(self._offset) - p.depth_trim_seen_m
        if seen > 0.0:
            self.trim -= math.copysign(seen, self._offset) * dt / p.depth_trim_s

    def _react(self, t: float, depth_m: float) -> None:
        goal, direction = self._watch
        passed = direction * (depth_m - goal)             # m beyond the goal, in the direction of the change
        p = self.p
        if self._nudging:
            if passed < p.overshoot_seen_m / 2:           # the robot turns back: the stick back to the goal
                self._nudge, self._nudging, self._watch = 0.0, False, None
            return
        if self._seen_at is None:
            if self.sent == self.goal and passed > p.overshoot_seen_m:
                self._seen_at = t
            return
        if t - self._seen_at < p.reaction_time_s:
            return
        if passed <= 0.0:                                  # already back when he moves the stick
            self._watch = None
            return
        if p.overshoot_response == "nudge":
            self._nudge, self._nudging = -direction * p.nudge_gain * passed, True
        else:
            self._held, self._watch = depth_m, None
        self.recommands.append((t, p.overshoot_response, self.wanted))
