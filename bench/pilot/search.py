"""What the pilot sees of the object: the downward camera, and the sonar (abstract, Sec. 5.1).

"The robot was operated by a pilot from outside of the pool and was guided using a camera
and sonar in a teleoperated way."  At the approach depth the pilot looks at the camera;
when the object is not in its view he hovers for a sonar scan, which gives him a fix of
the object that misses it across the beam by (range x a bearing error), flies there and
looks again.  Positions in {n} (m), NED, depth down.
"""
from __future__ import annotations

import math

import numpy as np

from ..scenario.pilot import Pilot


class Eyes:
    """The camera's view and the sonar's fixes of an object lying at ``object_xy`` with its top at
    ``object_top_m`` deep; ``rng`` draws the sonar's bearing errors (the pilot's own stream)."""

    def __init__(self, p: Pilot, object_xy: tuple[float, float], object_top_m: float, rng: np.random.Generator):
        self.p = p
        self.object_xy = object_xy
        self.object_top_m = object_top_m
        self.rng = rng
        self.fixes = 0

    def view_radius_m(self, depth_m: float) -> float:
        """Radius (m) of the floor area the camera shows around the robot, at the object's top."""
        height = self.object_top_m - depth_m
        return height * math.tan(self.p.camera_half_fov_rad) if height > 0.0 else 0.0

    def sees(self, x_m: float, y_m: float, depth_m: float) -> bool:
        """The object is in the camera's view of a robot at (x, y, depth)."""
        distance = math.hypot(self.object_xy[0] - x_m, self.object_xy[1] - y_m)
        return distance <= self.view_radius_m(depth_m)

    def sonar_fix(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Where a sonar scan from (x, y) puts the object: its bearing off by a normal error of
        ``sonar_bearing_error_rad`` (1 sigma), its range right (a sonar's range resolution is cm)."""
        self.fixes += 1
        dx, dy = self.object_xy[0] - x_m, self.object_xy[1] - y_m
        error = float(self.rng.normal(0.0, self.p.sonar_bearing_error_rad))
        c, s = math.cos(error), math.sin(error)
        return x_m + c * dx - s * dy, y_m + s * dx + c * dy
