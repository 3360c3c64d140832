"""The object to grasp: where it is, when the gripper captures it, how it settles.

The bench decides capture the way the pool does: when the gripper has closed,
the object is caught if its centre is within the capture radius of the grasp
point.  A caught object becomes the FMU's payload at the position where it was
caught (an off-centre grasp gives the roll offset the paper reports); a released
object sinks (or rises) at its terminal speed until it rests on the floor.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..canbus.attitude import body_to_ned_matrix
from ..fmu import Payload
from ..scenario.loader import Object


@dataclass
class GraspObject:
    """State of the object of Table 1 in the pool."""

    spec: Object
    floor_depth_m: float
    rho_kg_m3: float
    g_mps2: float

    def __post_init__(self) -> None:
        self.position = [self.spec.x_m, self.spec.y_m, self.rest_depth_m]
        self.held = False
        self.offset_b: tuple[float, float, float] | None = None   # position in {b} while held
        self.captures = 0

    @property
    def rest_depth_m(self) -> float:
        return self.floor_depth_m - self.spec.height_m / 2

    @property
    def grasp_point(self) -> list[float]:
        """Where the fingers must close: ``hang_m`` above the object's centre (a stem, a rope)."""
        return [self.position[0], self.position[1], self.position[2] - self.spec.hang_m]

    @property
    def net_weight_N(self) -> float:
        """(m - rho V) g: what the payload adds to the robot's net weight."""
        return (self.spec.mass_kg - self.rho_kg_m3 * self.spec.volume_m3) * self.g_mps2

    def try_capture(self, grasp_point_n, grasp_point_b, eta_2) -> bool:
        """Called when the gripper has closed; attaches the object if its grasp point is within reach.

        The object is held where it was caught: its centre, in {b}, is the grasp
        point of the gripper plus the miss (R^T d) plus ``hang_m`` below."""
        if self.held:
            return True
        target = self.grasp_point
        d = [target[i] - grasp_point_n[i] for i in range(3)]
        if math.sqrt(sum(c * c for c in d)) > self.spec.capture_radius_m:
            return False
        R = body_to_ned_matrix(*eta_2)
        d_b = [sum(R[j][i] * d[j] for j in range(3)) for i in range(3)]   # R^T d
        self.offset_b = (grasp_point_b[0] + d_b[0], grasp_point_b[1] + d_b[1],
                         grasp_point_b[2] + d_b[2] + self.spec.hang_m)
        self.held = True
        self.captures += 1
        return True

    def payload(self) -> Payload | None:
        """The FMU payload while held, else None."""
        if not self.held:
            return None
        s = self.spec
        return Payload(mass_kg=s.mass_kg, volume_m3=s.volume_m3, position_b_m=self.offset_b,
                       added_mass_kg=s.added_mass_kg, drag_Kq=s.drag_Kq)

    def release(self) -> None:
        self.held = False

    def update(self, h_s: float, eta_1, eta_2) -> None:
        """Move with the robot while held; otherwise settle toward the floor."""
        if self.held:
            R = body_to_ned_matrix(*eta_2)
            o = self.offset_b
            for i in range(3):
                self.position[i] = eta_1[i] + R[i][0] * o[0] + R[i][1] * o[1] + R[i][2] * o[2]
            return
        rest = self.rest_depth_m
        if self.position[2] < rest or self.net_weight_N < 0:
            drag = max(self.spec.drag_Kq, 0.5 * self.rho_kg_m3 * 1.0 * math.pi * (self.spec.height_m / 2) ** 2)
            v = math.copysign(math.sqrt(abs(self.net_weight_N) / drag), self.net_weight_N)
            self.position[2] = min(max(self.position[2] + v * h_s, 0.0), rest)
