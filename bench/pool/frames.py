"""The robot's pose and motion at t_k, as the pool models need them, computed once per step.

Fossen notation: eta_1 = (x, y, z) in {n} (NED, z down = depth), eta_2 = (phi, theta, psi),
nu_1 = (u, v, w) and nu_2 = (p, q, r) in {b}.  ``R`` is R_I^B(eta_2) of the paper's (1),
{n} -> {b}; its transpose maps {b} -> {n}.  Plain floats (a step of the co-simulation is
about 150 us; numpy calls on 3-vectors would cost more than the models themselves).
"""
from __future__ import annotations

from typing import Sequence

from ..canbus.attitude import rotation_n_to_b
from ..fmu.variables import INDEX

_I_NU_DOT = INDEX["du"]
_I_THRUST = INDEX["thrust1"]
assert tuple(INDEX[n] for n in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")) == tuple(range(12))


def cross(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """a x b of two 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class Motion:
    """eta, nu, nu' and the thrusts of one sample y(t_k) of the FMU outputs, with R_I^B of (1)."""

    __slots__ = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "R", "outputs")

    def __init__(self, y: Sequence[float]):
        self.outputs = y
        (self.x, self.y, self.z, phi, theta, psi, self.u, self.v, self.w, self.p, self.q, self.r) = y[:12]
        self.phi, self.theta, self.psi = phi, theta, psi
        self.R = rotation_n_to_b(phi, theta, psi)         # (1), rows: {n} -> {b}

    @property
    def nu_dot(self) -> Sequence[float]:
        """(u', v', w', p', q', r') in {b} (m/s2, rad/s2)."""
        return self.outputs[_I_NU_DOT:_I_NU_DOT + 6]

    @property
    def thrust(self) -> Sequence[float]:
        """The four thrusts (N), thrusters 1-4."""
        return self.outputs[_I_THRUST:_I_THRUST + 4]

    def to_b(self, a: Sequence[float]) -> tuple[float, float, float]:
        """A vector in {n} in {b} coordinates: R_I^B a."""
        R = self.R
        return (R[0] * a[0] + R[1] * a[1] + R[2] * a[2], R[3] * a[0] + R[4] * a[1] + R[5] * a[2],
                R[6] * a[0] + R[7] * a[1] + R[8] * a[2])

    def to_n(self, a: Sequence[float]) -> tuple[float, float, float]:
        """A vector in {b} in {n} coordinates: (R_I^B)^T a."""
        R = self.R
        return (R[0] * a[0] + R[3] * a[1] + R[6] * a[2], R[1] * a[0] + R[4] * a[1] + R[7] * a[2],
                R[2] * a[0] + R[5] * a[1] + R[8] * a[2])

    @property
    def down_b(self) -> tuple[float, float, float]:
        """The NED down axis in {b} (the third column of R_I^B)."""
        R = self.R
        return (R[2], R[5], R[8])

    def velocity_n(self) -> tuple[float, float, float]:
        """eta_1' = (R_I^B)^T nu_1 of (4), m/s in {n}."""
        return self.to_n((self.u, self.v, self.w))

    def point_acceleration_n(self, r_b: Sequence[float]) -> tuple[float, float, float]:
        """Acceleration in {n} (m/s2) of the body point r_b (m, in {b}):
        (R_I^B)^T (nu_1' + nu_2 x nu_1 + nu_2' x r + nu_2 x (nu_2 x r))."""
        du, dv, dw, dp, dq, dr = self.nu_dot
        omega = (self.p, self.q, self.r)
        a = cross(omega, (self.u, self.v, self.w))
        b = cross((dp, dq, dr), r_b)
        c = cross(omega, cross(omega, r_b))
        return self.to_n((du + a[0] + b[0] + c[0], dv + a[1] + b[1] + c[1], dw + a[2] + b[2] + c[2]))


def add_at(acc: list[float], motion: Motion, F_n: Sequence[float], r_b: Sequence[float]) -> None:
    """Add to ``acc`` = [F_n (N, {n}, at the body origin), M_b (N m, {b})] a force F_n acting at
    the body point r_b: the force, and its moment r_b x (R_I^B F_n) about the body origin."""
    m = cross(r_b, motion.to_b(F_n))
    acc[0] += F_n[0]
    acc[1] += F_n[1]
    acc[2] += F_n[2]
    acc[3] += m[0]
    acc[4] += m[1]
    acc[5] += m[2]
