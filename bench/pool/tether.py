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
from .frames import Motion, add_at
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
        vx, vy, _ = m.velocity_n()
        c = -self.drag_per_m * length * math.sqrt(vx * vx + vy * vy)
        return (c * vx, c * vy, self.weight_N_per_m * length)

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        add_at(acc, m, self.pull_n(m), self.r_b)
        tau = self.spec.twist_bias_Nm + (self.twist.step()[0] if self.twist is not None else 0.0)
        self.twist_Nm = tau
        R = m.R                                     # (0, 0, tau) in {n}, about the vertical, into {b}
        acc[3] += tau * R[2]
        acc[4] += tau * R[5]
        acc[5] += tau * R[8]
