"""``[pool.tether]``: the two cables from the surface (paper Sec. 2, "tethered with two lines").

Yaw: tau_cable of eq. (20), "unknown and a function of the position of the cables", is a
constant bias plus a slowly varying twist torque (a first-order Gauss-Markov process),
about the vertical: M_b = R_I^B (0, 0, tau).  The FMU's tether spring ([plant].tether_k,
tether_psi0, tether_bias) stays as it is: the twist stiffness.

Pull, at the attachment point r_a ({b}, on the top of the robot), over the length in the
water L = max(z_a, 0) + slack (z_a: the attachment's depth):

    F_n = (-c_d L |v_h| v_x, -c_d L |v_h| v_y, n w L),   c_d = 0.5 rho Cd n d

with v_h the robot's horizontal velocity in {n} (the cable hangs vertically, so only
horizontal motion is across it), n cables of diameter d and wet weight w per metre (the
whole length's weight and drag on the robot: an upper bound, calibrated by w and Cd).
Its moment about the body origin, r_a x (R_I^B F_n), goes into M_ext.
"""
from __future__ import annotations

import math
from typing import Mapping

from ..scenario.pool.water import Tether
from .frames import Motion
from .noise import GaussMarkov, stream


class TetherModel:
    """The tether's pull and twist for one run (``add`` each step)."""

    name = "tether"

    def __init__(self, spec: Tether, plant: Mapping[str, float], seed: int, h_s: float):
        self.spec = spec
        self.r_b = tuple(spec.attach_b_m)
        self.weight_N_per_m = spec.lines * spec.wet_weight_N_per_m
        self.drag_per_m = 0.5 * plant["rho"] * spec.drag_coefficient * spec.lines * spec.diameter_m   # N s2/m3
        self.twist = (GaussMarkov(spec.twist_std_Nm, spec.twist_time_s, h_s, stream(seed, self.name, "twist"))
                      if spec.twist_std_Nm > 0 else None)
        self.twist_Nm = spec.twist_bias_Nm

    def length_m(self, m: Motion) -> float:
        """Cable in the water: the attachment's depth (not above the surface) plus the slack (m)."""
        R, r = m.R, self.r_b
        z_a = m.z + R[2] * r[0] + R[5] * r[1] + R[8] * r[2]
        return (z_a if z_a > 0.0 else 0.0) + self.spec.slack_m

    def pull_n(self, m: Motion) -> tuple[float, float, float]:
        """The cables' force on the robot at the attachment point, in {n} (N)."""
        length = self.length_m(m)
        R, u, v, w = m.R, m.u, m.v, m.w
        vx = R[0] * u + R[3] * v + R[6] * w                 # eta_1' = (R_I^B)^T nu_1, horizontal part
        vy = R[1] * u + R[4] * v + R[7] * w
        c = -self.drag_per_m * length * math.sqrt(vx * vx + vy * vy)
        return (c * vx, c * vy, self.weight_N_per_m * length)

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        fx, fy, fz = self.pull_n(m)
        R = m.R
        bx = R[0] * fx + R[1] * fy + R[2] * fz             # R_I^B F_n
        by = R[3] * fx + R[4] * fy + R[5] * fz
        bz = R[6] * fx + R[7] * fy + R[8] * fz
        r0, r1, r2 = self.r_b
        tau = self.spec.twist_bias_Nm + (self.twist.step()[0] if self.twist is not None else 0.0)
        self.twist_Nm = tau
        acc[0] += fx
        acc[1] += fy
        acc[2] += fz
        acc[3] += r1 * bz - r2 * by + tau * R[2]            # r_a x F_b, and (0, 0, tau) of {n} in {b}
        acc[4] += r2 * bx - r0 * bz + tau * R[5]
        acc[5] += r0 * by - r1 * bx + tau * R[8]
