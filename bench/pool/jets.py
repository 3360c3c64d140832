"""``[pool.jets]``: the thrusters' jets on the held object, a thrust deduction.

A thruster that pushes the robot up (its force along {b} z, B_3i F_i of (15), negative) sends
its jet down, toward the object the gripper holds under the robot.  Where the object's
silhouette (a disc of diameter D = [object].width_m about its centre, in the {b} x-y plane)
covers the jet (a disc of radius r_j about the thruster), the object takes the share a
(``absorbed_fraction``) of the momentum of the part of the jet that crosses it.  Held by the
gripper, it gives that force back to the robot: the robot loses the share

    b_i = a * A(d_i; r_j, D / 2) / (pi r_j^2)

of thruster i's generalised force, tau_lost = -b_i B_i F_i (B_i the i-th column of (15)),
A the area where the jet's disc and the object's overlap (d_i: their centres' distance).
This is the thrust deduction of a hull in a propeller's slipstream (marine propulsion's
T_eff = (1 - t) T), here only while the object is held and only for the thrusters whose
jets point at it; a thruster pushing down blows away from it.  The thrusters sit where (15)'s
roll and pitch rows put them, (x_i, y_i) = (-B_5i, B_4i) / cos(alpha): (-x_bar, -y_bar),
(x_bar, -y_bar), (x_bar, y_bar), (-x_bar, y_bar) in {b}.  The object's centre is where it is held (``obj.offset_b``), or
where it swings with ``[pool.swing]``.  Held rigidly, the object passes the lost share to the
frame on the jet's line (the moment of B_i too); swinging about the fingers, it passes the force at
the pivot and, about the axes the hold clamps (``[pool.swing].hold``: a rope none, a stem {b} y and
z), the share beta (``stem_moment_fraction``) of the jets' moment about the pivot,
beta (M_lost - r_p x F_lost): the leaves bend under the jets, so a clamped stem passes part of what a
rigid disc would (beta = 1: the rigid hold's moment on those axes).  The rest of that moment, which
would swing the object, is not modelled.  The controller knows nothing of it.
"""
from __future__ import annotations

import math
from typing import Mapping

from ..scenario.loader import Object
from ..scenario.pool.water import Jets
from ..twin import allocation
from .frames import Motion, add_at, cross


def overlap_area_m2(d: float, r: float, R: float) -> float:
    """Area (m2) where two discs of radii r and R whose centres are d apart overlap."""
    if d >= r + R:
        return 0.0
    if d <= abs(R - r):
        return math.pi * min(r, R) ** 2
    a = r * r * math.acos((d * d + r * r - R * R) / (2.0 * d * r))
    b = R * R * math.acos((d * d + R * R - r * r) / (2.0 * d * R))
    return a + b - 0.5 * math.sqrt((-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R))


class JetsModel:
    """The jets on the held object for one run: :meth:`hold`, :meth:`release`, ``add`` each step."""

    name = "jets"

    def __init__(self, spec: Jets, obj: Object, plant: Mapping[str, float], swing=None):
        self.spec, self.swing = spec, swing
        self.radius_m = obj.width_m / 2.0
        self.acts = self.radius_m > 0.0 and spec.absorbed_fraction > 0.0
        B = allocation(plant["alpha"], plant["x_bar"], plant["y_bar"])
        self.columns = [tuple(float(B[j, i]) for j in range(6)) for i in range(4)]
        c = math.cos(plant["alpha"])                              # where (15)'s roll and pitch rows put them:
        self.thrusters_b = tuple((-col[4] / c, col[3] / c) for col in self.columns)   # K = y F_z, M = -x F_z
        self.jet_area_m2 = math.pi * spec.jet_radius_m ** 2
        self.centre_b: tuple[float, float, float] | None = None   # the object's centre while held

    def hold(self, obj) -> None:
        self.centre_b = obj.offset_b

    def release(self) -> None:
        self.centre_b = None

    def object_xy_b(self, m: Motion) -> tuple[float, float]:
        """Where the object's centre is, in {b} x-y (m): held rigidly, or at the end of its swing."""
        swing = self.swing
        if swing is not None and swing.held:
            u_b = m.to_b(swing.direction_n())
            px, py, _ = swing.pivot_b
            return px + swing.L * u_b[0], py + swing.L * u_b[1]
        return self.centre_b[0], self.centre_b[1]

    def shares(self, m: Motion) -> list[float]:
        """b_i of each thruster (1): the share of its thrust the object takes, were its jet to point at it."""
        ox, oy = self.object_xy_b(m)
        r, R, a = self.spec.jet_radius_m, self.radius_m, self.spec.absorbed_fraction
        return [a * overlap_area_m2(math.hypot(tx - ox, ty - oy), r, R) / self.jet_area_m2
                for tx, ty in self.thrusters_b]

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        if self.centre_b is None or not self.acts:
            return
        thrust = m.thrust
        lost = [0.0] * 6
        for b, column, F in zip(self.shares(m), self.columns, thrust):
            if column[2] * F < 0.0 and b > 0.0:               # pushes up: the jet points down, at the object
                for j in range(6):
                    lost[j] -= b * column[j] * F
        F_n = m.to_n(lost[:3])
        if self.swing is not None and self.swing.held:
            pivot = self.swing.pivot_b
            add_at(acc, m, F_n, pivot)                       # through the rope: at the pivot
            beta = self.spec.stem_moment_fraction
            clamped = self.swing.clamped_axes
            if beta > 0.0 and any(clamped):                  # the share of the jets' moment about it the hold passes
                r_x_F = cross(pivot, lost[:3])
                for j in range(3):
                    acc[3 + j] += beta * clamped[j] * (lost[3 + j] - r_x_F[j])
            return
        for j, value in enumerate((*F_n, *lost[3:])):        # held rigidly: on the jets' lines, B_i's moments
            acc[j] += value
