"""``[pool.swing]``: an object hanging on a rope swings as a damped spherical pendulum (``hold =
"rope"``); clamped at a stem (``"stem"``, :class:`StemModel`), as a planar one across the robot.

The FMU holds the payload rigidly, ``hang_m`` below the grasp point along {b} z.  Here the
object (mass m, volume V, added mass m_a, drag K_q: [object]) swings about the grasp point
(the pivot, r_p in {b}) on a rope of length L = [object].hang_m.  Its direction from the
pivot is the unit vector u in {n}; with the effective gravity per unit of (m + m_a), driven by
the pivot's acceleration a_p (from the FMU's nu, nu' at t_k):

    g_e = gamma g e_z - a_p,   gamma = (m - rho V) / (m + m_a)

the bob moves on the sphere of radius L:

    u'' = (g_e - (g_e . u) u) / L - |u'|^2 u - (c + k |v|) u'

(the tangential part of g_e, the centripetal term that keeps |u| = 1, and the damping), with
the bob's speed |v| = L |u'|, c = 2 zeta omega_0 (``damping_ratio``) and k = K_q / (m + m_a)
(the object's drag).  Small angles: omega_0^2 = gamma g / L, the submerged pendulum's period
T = 2 pi sqrt(L (m + m_a) / ((m - rho V) g)).  Semi-implicit Euler on (u, u') with u
renormalised and u' kept tangent, sub-steps of omega dt <= 0.05 (omega: the larger of omega_0
and the swing's rate |u'|).  The vector form has no singular direction: a near-neutral object
(the bottle: gamma g = 0.17 m/s^2) is thrown far out by the robot's own accelerations, and the
angles of a spherical parametrisation become singular when the rope lies horizontal (a bottle
run blew up so, pitch -1.8e8 rad).  The rope is taken as a rod (never slack; assumed).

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
    #: the components ({b} x, y, z) of a moment about the pivot that the hold passes to the robot: a rope, none
    clamped_axes = (0.0, 0.0, 0.0)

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
        self.u: tuple[float, float, float] | None = None        # from the pivot to the object ({n}), while held
        self.du: tuple[float, float, float] = (0.0, 0.0, 0.0)   # u' (1/s, {n})
        self.pivot_b: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._v_rel = (0.0, 0.0, 0.0)                           # L u' at the end of the last step ({n}, m/s)

    def hold(self, obj, m: Motion) -> None:
        """The object was caught (``obj.offset_b`` is its rigid position): it starts hanging along {b} z."""
        if not self.swings:
            return
        x, y, z = obj.offset_b
        self.pivot_b = (x, y, z - self.L)
        self.u, self.du = m.to_n((0.0, 0.0, 1.0)), (0.0, 0.0, 0.0)
        self._v_rel = (0.0, 0.0, 0.0)

    @property
    def held(self) -> bool:
        return self.u is not None

    def release(self) -> None:
        self.u = None

    def direction_n(self) -> tuple[float, float, float]:
        """u, from the pivot to the object, in {n}."""
        return self.u

    def angles(self) -> tuple[float, float]:
        """(a, b) (rad): the swing about {n} y (toward +x) and about {n} x (toward +y),
        u = (sin a cos b, sin b, cos a cos b)."""
        ux, uy, uz = self.u
        return math.atan2(ux, uz), math.asin(max(-1.0, min(1.0, uy)))

    def kinematics(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(u, L u'): the direction from the pivot to the object and its velocity relative to the pivot
        (m/s), in {n}."""
        L = self.L
        return self.u, (L * self.du[0], L * self.du[1], L * self.du[2])

    def advance(self, h: float, g_e: tuple[float, float, float]) -> None:
        """The pendulum over h seconds in the effective gravity g_e ({n}, m/s2)."""
        (ux, uy, uz), (wx, wy, wz) = self.u, self.du
        gx, gy, gz = g_e
        L, c, k = self.L, self.c_lin, self.k_quad
        rate = math.sqrt(wx * wx + wy * wy + wz * wz)
        n = max(1, math.ceil(max(self.omega0, rate) * h / _MAX_OMEGA_DT))
        dt = h / n
        for _ in range(n):
            w2 = wx * wx + wy * wy + wz * wz
            gu = gx * ux + gy * uy + gz * uz
            damp = c + k * L * math.sqrt(w2)
            wx += dt * ((gx - gu * ux) / L - w2 * ux - damp * wx)
            wy += dt * ((gy - gu * uy) / L - w2 * uy - damp * wy)
            wz += dt * ((gz - gu * uz) / L - w2 * uz - damp * wz)
            ux, uy, uz = ux + dt * wx, uy + dt * wy, uz + dt * wz
            norm = math.sqrt(ux * ux + uy * uy + uz * uz)
            ux, uy, uz = ux / norm, uy / norm, uz / norm
            radial = wx * ux + wy * uy + wz * uz                   # u' stays tangent to the sphere
            wx, wy, wz = wx - radial * ux, wy - radial * uy, wz - radial * uz
        self.u, self.du = (ux, uy, uz), (wx, wy, wz)

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        if self.u is None:
            return
        a_p = m.point_acceleration_n(self.pivot_b)
        before = self._v_rel
        self.advance(h, (-a_p[0], -a_p[1], self.gamma_g - a_p[2]))
        u, after = self.kinematics()
        self._v_rel = after
        f = -self.mass_kg / h
        add_at(acc, m, (f * (after[0] - before[0]), f * (after[1] - before[1]), f * (after[2] - before[2])),
               self.pivot_b)
        self._add_weight_moved(acc, m, m.to_b(u))

    def _add_weight_moved(self, acc: list[float], m: Motion, u_b) -> None:
        """The net weight at the swung position instead of the rigid one: L (u_b - e_3) x W e_b."""
        e_b, L, W = m.down_b, self.L, self.weight_N
        moment = cross((L * u_b[0], L * u_b[1], L * (u_b[2] - 1.0)), (W * e_b[0], W * e_b[1], W * e_b[2]))
        acc[3] += moment[0]
        acc[4] += moment[1]
        acc[5] += moment[2]


class StemModel(SwingModel):
    """A stem clamped between fingers that close along {b} x (``[pool.swing].hold = "stem"``): the object
    turns only about the line through the two contacts, {b} x, as a planar pendulum across the robot, and
    moves with the robot in pitch and yaw.  Its angle phi from {b} z toward {b} y, relative to the body,
    u_b = (0, sin phi, cos phi), t_b = (0, cos phi, -sin phi):

        L phi'' = g_e,b . t_b + L p' - (c + k L |phi'|) L phi'

    (g_e,b = gamma g e_b - a_p,b the effective gravity in {b}; p' the robot's roll acceleration, which
    the free bob does not follow).  The FMU's rigid payload already carries the object in pitch and yaw;
    what is added is the swing's: the weight at the swung position (as the rope's) and the reaction of
    the bob's motion relative to the body, -(m + m_a) L (phi'' t_b - phi'^2 u_b), at the pivot (in the
    {b} y-z plane: no moment about the pivot but its {b} x one, which the hinge does not pass)."""

    #: the components ({b} x, y, z) of a moment about the pivot that the hold passes to the robot
    clamped_axes = (0.0, 1.0, 1.0)

    def hold(self, obj, m: Motion) -> None:
        super().hold(obj, m)
        self.phi, self.dphi = 0.0, 0.0
        self._v_rel_b = (0.0, 0.0, 0.0)

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        if self.u is None:
            return
        a_p = m.to_b(m.point_acceleration_n(self.pivot_b))
        e_b, L, gg = m.down_b, self.L, self.gamma_g
        ge = (gg * e_b[0] - a_p[0], gg * e_b[1] - a_p[1], gg * e_b[2] - a_p[2])
        dp = m.nu_dot[3]
        c, k = self.c_lin, self.k_quad
        phi, dphi = self.phi, self.dphi
        n = max(1, math.ceil(max(self.omega0, abs(dphi)) * h / _MAX_OMEGA_DT))
        dt = h / n
        for _ in range(n):
            tangential = ge[1] * math.cos(phi) - ge[2] * math.sin(phi)
            dphi += dt * (tangential / L + dp - (c + k * L * abs(dphi)) * dphi)
            phi += dt * dphi
        self.phi, self.dphi = phi, dphi
        u_b = (0.0, math.sin(phi), math.cos(phi))
        self.u = m.to_n(u_b)
        after = (0.0, L * dphi * math.cos(phi), -L * dphi * math.sin(phi))     # L phi' t_b
        before, self._v_rel_b = self._v_rel_b, after
        f = -self.mass_kg / h
        add_at(acc, m, m.to_n((0.0, f * (after[1] - before[1]), f * (after[2] - before[2]))), self.pivot_b)
        self._add_weight_moved(acc, m, u_b)
