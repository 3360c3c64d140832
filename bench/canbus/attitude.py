"""How ahrs.Solution carries the attitude: Euler angles (1) <-> quaternion, one convention for all.

``orientation_xyzw`` is the rotation from the NED frame {i} to the body frame
{b} by the ZYX Euler angles eta_2 = (phi, theta, psi) of (1): Hamilton
quaternion, scalar last as the DSDL orders it, the same as ArduPilot's
``Quaternion::from_euler``.  Its rotation matrix R(q) maps body coordinates to
NED coordinates, v_i = R(q) v_b, so R(q) = R_I^B(eta_2)^T of (1).

Used by the bench's AHRS model to publish and by the controller to read.
"""
from __future__ import annotations

import math
from typing import Sequence


def quaternion_xyzw_from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the ZYX Euler angles roll ``phi``, pitch ``theta``, yaw ``psi`` (rad)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def euler_from_quaternion_xyzw(q: Sequence[float]) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad) of a quaternion (x, y, z, w); it need not be exactly normalised (float16)."""
    x, y, z, w = (float(c) for c in q)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm == 0.0:
        raise ValueError("euler_from_quaternion_xyzw: zero quaternion")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    phi = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    psi = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return phi, theta, psi


def rotation_n_to_b(phi: float, theta: float, psi: float) -> tuple[float, ...]:
    """R_I^B(eta_2) of (1), its nine entries row by row: coordinates in {n} (NED) -> coordinates in {b}.

    The one copy of the rotation: the sensors, the object, the pool's models and the twin take it from here."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (cp * ct, sp * ct, -st,
            -sp * cf + cp * st * sf, cp * cf + sp * st * sf, sf * ct,
            sp * sf + cp * st * cf, -cp * sf + sp * st * cf, cf * ct)


def body_to_ned_matrix(phi: float, theta: float, psi: float) -> list[list[float]]:
    """R_I^B(eta_2)^T of (1), as rows: maps body coordinates to NED coordinates."""
    r = rotation_n_to_b(phi, theta, psi)
    return [[r[i], r[3 + i], r[6 + i]] for i in range(3)]
