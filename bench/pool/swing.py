"""``[pool.swing]``: an object hanging on a rope swings as a damped spherical pendulum.

The FMU holds the payload rigidly, ``hang_m`` below the grasp point along {b} z.  Here the
object (mass m, volume V, added mass m_a, drag K_q: [object]) swings about the grasp point
(the pivot, r_p in {b}) on a rope of length L = [object].hang_m.  Its direction from the
pivot in {n} is u = (sin a cos b, sin b, cos a cos b); with the effective gravity per unit
of (m + m_a), driven by the pivot's acceleration a_p (from the FMU's nu, nu' at t_k):

    g_e = gamma g e_z - a_p,   gamma = (m - rho V) / (m + m_a)

the Lagrangian L^2 (b'^2 + a'^2 cos^2 b) / 2 + L g_e.u gives

    a'' = (g_x cos a - g_z sin a) / (L cos b) + 2 a' b' tan b - (c + k |v|) a'
    b'' = (g_y cos b - (g_x sin a + g_z cos a) sin b) / L - a'^2 sin b cos b - (c + k |v|) b'

with the bob's speed |v| = L sqrt(b'^2 + a'^2 cos^2 b), c = 2 zeta omega_0 (``damping_ratio``)
and k = K_q / (m + m_a) (the object's drag).  Small angles: omega_0^2 = gamma g / L, the
submerged pendulum's period T = 2 pi sqrt(L (m + m_a) / ((m - rho V) g)).  Semi-implicit
Euler, sub-steps of omega_0 dt <= 0.05.

What the robot feels beyond the rigid payload (applied through F_ext / M_ext):

- the net weight (m - rho V) g at the swung position instead of the rigid one:
  M_b = L (u_b - e_3) x W e_b (u_b = R_I^B u, e_b = R_I^B e_z);
- the swing's reaction, -(m + m_a) L u'' over the step (the change of the bob's velocity
  relative to the pivot), at the pivot: its force and moment r_p x F.

An object that floats (m <= rho V) or hangs at the fingers (hang_m = 0) does not swing.
"""
from __future__ import annotations

import math
from typing import Mapping

from ..scenario.loader import Object
from ..scenario.pool.water import Swing
from .frames import Motion, add_at, cross

_MAX_OMEGA_DT = 0.05


def period_s(obj: Object, rho: float, g: float) -> float:
    """T = 2 pi sqrt(L (m + m_a) / ((m - rho V) g)) of the object on its rope (s; inf if it floats)."""
    weight = (obj.mass_kg - rho * obj.volume_m3) * g
    if weight <= 0:
        return math.inf
    return 2.0 * math.pi * math.sqrt(obj.hang_m * (obj.mass_kg + obj.added_mass_kg) / weight)


class SwingModel:
    """The pendulum of the held object for one run: :meth:`hold`, :meth:`release`, ``add`` each step."""

    name = "swing"

    def __init__(self, spec: Swing, obj: Object, plant: Mapping[str, float], h_s: float):
        self.spec, self.obj = spec, obj
        rho, g = plant["rho"], plant["g"]
        mass = obj.mass_kg + obj.added_mass_kg
        self.weight_N = (obj.mass_kg - rho * obj.volume_m3) * g
        self.mass_kg = mass
        self.L = obj.hang_m
        self.swings = self.L > 0.0 and self.weight_N > 0.0
        self.gamma_g = self.weight_N / mass                      # m/s2
        self.omega0 = math.sqrt(self.gamma_g / self.L) if self.swings else 0.0
        self.c_lin = 2.0 * spec.damping_ratio * self.omega0     # 1/s
        self.k_quad = obj.drag_Kq / mass                         # 1/m
        self.substeps = max(1, math.ceil(self.omega0 * h_s / _MAX_OMEGA_DT))
        self.state: list[float] | None = None                   # a, b (rad), a', b' (rad/s) while held
        self.pivot_b: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._v_rel = (0.0, 0.0, 0.0)                           # L u' at the end of the last step ({n}, m/s)

    def hold(self, obj, m: Motion) -> None:
        """The object was caught (``obj.offset_b`` is its rigid position): it starts hanging along {b} z."""
        if not self.swings:
            return
        x, y, z = obj.offset_b
        self.pivot_b = (x, y, z - self.L)
        u = m.to_n((0.0, 0.0, 1.0))
        self.state = [math.atan2(u[0], u[2]), math.asin(max(-1.0, min(1.0, u[1]))), 0.0, 0.0]
        self._v_rel = (0.0, 0.0, 0.0)

    def release(self) -> None:
        self.state = None

    def direction_n(self) -> tuple[float, float, float]:
        """u, from the pivot to the object, in {n}."""
        return self.kinematics()[0]

    def kinematics(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(u, L u'): the direction from the pivot to the object and its velocity relative to the pivot
        (m/s), in {n}."""
        a, b, da, db = self.state
        ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
        L = self.L
        return ((sa * cb, sb, ca * cb),
                (L * (ca * cb * da - sa * sb * db), L * cb * db, L * (-sa * cb * da - ca * sb * db)))

    def advance(self, h: float, g_e: tuple[float, float, float]) -> None:
        """The pendulum over h seconds in the effective gravity g_e ({n}, m/s2)."""
        a, b, da, db = self.state
        gx, gy, gz = g_e
        L, c, k = self.L, self.c_lin, self.k_quad
        dt = h / self.substeps
        for _ in range(self.substeps):
            ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
            damp = c + k * L * math.sqrt(db * db + da * da * cb * cb)
            dda = (gx * ca - gz * sa) / (L * cb) + 2.0 * da * db * sb / cb - damp * da
            ddb = (gy * cb - (gx * sa + gz * ca) * sb) / L - da * da * sb * cb - damp * db
            da += dt * dda
            db += dt * ddb
            a += dt * da
            b += dt * db
        self.state = [a, b, da, db]

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        if self.state is None:
            return
        a_p = m.point_acceleration_n(self.pivot_b)
        before = self._v_rel
        self.advance(h, (-a_p[0], -a_p[1], self.gamma_g - a_p[2]))
        u, after = self.kinematics()
        self._v_rel = after
        f = -self.mass_kg / h
        add_at(acc, m, (f * (after[0] - before[0]), f * (after[1] - before[1]), f * (after[2] - before[2])),
               self.pivot_b)
        u_b, e_b, L, W = m.to_b(u), m.down_b, self.L, self.weight_N
        moment = cross((L * u_b[0], L * u_b[1], L * (u_b[2] - 1.0)), (W * e_b[0], W * e_b[1], W * e_b[2]))
        acc[3] += moment[0]
        acc[4] += moment[1]
        acc[5] += moment[2]
