"""``[pool.waves]``: the pool's small surface waves (chop), linear deep-water theory.

A regular wave of height H (amplitude zeta = H/2) and period T going along d = (cos beta,
sin beta, 0) in {n}: omega = 2 pi / T, k = omega^2 / g (deep water), phase
theta = k d.(x, y) - omega t + theta_0 (theta_0 drawn once).  The dynamic pressure
p = rho g zeta exp(-k z) cos(theta) (z: depth) accelerates the water by

    a_n = omega^2 zeta exp(-k z) (sin(theta) d + cos(theta) e_z)

Force on the hull, small against the wave length (Morison inertia: Froude-Krylov plus
diffraction through the added mass, assumed diagonal in {b}):

    F_b = (rho V + M_A) (R_I^B a_n),   M_A = diag(X_udot, Y_vdot, Z_wdot) of (9)

Moment: the pressure's second derivative across the hull (Froude-Krylov), about the
horizontal axis normal to d, with s2 = <r_h^2> - <r_z^2> of the displaced volume
(``shape_m2``, zero for a sphere):

    M_n = -rho g zeta k^2 exp(-k z) V s2 sin(theta) (d x e_z)

both at the body origin's depth, z clamped at the surface, held over the step at its middle.
"""
from __future__ import annotations

import math
from typing import Mapping

from ..scenario.pool.water import Waves
from .frames import Motion
from .noise import stream


class WavesModel:
    """The wave force and moment for one run (``add`` each step)."""

    name = "waves"

    def __init__(self, spec: Waves, plant: Mapping[str, float], seed: int, h_s: float):
        self.spec = spec
        g, rho, volume = plant["g"], plant["rho"], plant["volume"]
        self.omega = 2.0 * math.pi / spec.period_s                 # rad/s
        self.k = self.omega ** 2 / g                              # rad/m, deep water
        zeta = spec.height_m / 2.0
        self.d = (math.cos(spec.direction_rad), math.sin(spec.direction_rad))
        self.phase0 = float(stream(seed, self.name, "phase").uniform(0.0, 2.0 * math.pi))
        self.accel_mps2 = self.omega ** 2 * zeta                   # water acceleration at the surface
        self.mass_b_kg = tuple(rho * volume + plant[key] for key in ("X_udot", "Y_vdot", "Z_wdot"))
        self.moment_Nm = rho * g * zeta * self.k ** 2 * volume * spec.shape_m2   # at the surface
        self.axis_n = (self.d[1], -self.d[0], 0.0)                # d x e_z

    def decay(self, depth_m: float) -> float:
        """exp(-k z): 1 at the surface (and above it), e^-1 at z = 1/k."""
        return math.exp(-self.k * depth_m) if depth_m > 0.0 else 1.0

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        decay = math.exp(-self.k * m.z) if m.z > 0.0 else 1.0
        d0, d1 = self.d
        theta = self.k * (d0 * m.x + d1 * m.y) - self.omega * (t + 0.5 * h) + self.phase0
        s = math.sin(theta)
        a = self.accel_mps2 * decay
        ax, ay, az = a * s * d0, a * s * d1, a * math.cos(theta)        # a_n
        R, (mx, my, mz) = m.R, self.mass_b_kg
        bx = mx * (R[0] * ax + R[1] * ay + R[2] * az)                   # (rho V + M_A) R_I^B a_n
        by = my * (R[3] * ax + R[4] * ay + R[5] * az)
        bz = mz * (R[6] * ax + R[7] * ay + R[8] * az)
        acc[0] += R[0] * bx + R[3] * by + R[6] * bz                      # back to {n}
        acc[1] += R[1] * bx + R[4] * by + R[7] * bz
        acc[2] += R[2] * bx + R[5] * by + R[8] * bz
        moment = -self.moment_Nm * decay * s                             # M_n = moment (d x e_z)
        nx, ny = moment * self.axis_n[0], moment * self.axis_n[1]
        acc[3] += R[0] * nx + R[1] * ny                                  # R_I^B M_n
        acc[4] += R[3] * nx + R[4] * ny
        acc[5] += R[6] * nx + R[7] * ny
