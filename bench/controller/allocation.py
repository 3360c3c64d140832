"""Thrust allocation: wrench [F_Z, tau_X, tau_Y, tau_Z] -> four thrusts -> esc.RawCommand.

The rows Z, K, M, N of B(alpha) (15) form a 4x4 matrix B_r that is invertible
(its sign pattern is a Hadamard matrix), so the four thrusts that produce the
wrench are f = B_r^-1 w.  The remaining rows do not vanish: X = sin(alpha) (-1, 1, 1, -1) f
is the surge force that pitching produces (drone-style planar motion), Y = 0.

Saturation: each thrust is limited to [-F_rev, F_fwd] by the T200 curve.  When the
exact solution violates them, the yaw torque tau_Z is scaled down first (closed
form, the largest scale in [0, 1] that is feasible), keeping depth and attitude;
if depth and attitude alone are infeasible, yaw is dropped and the remaining
wrench is scaled uniformly (direction kept).  The saturation code is that of
udrobot.ControllerStatus.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from bench import t200


class Saturation(enum.IntEnum):
    """Saturation codes of udrobot.ControllerStatus.saturation."""

    NONE = 0      # SATURATION_NONE: wrench met exactly
    YAW = 1       # SATURATION_YAW: yaw torque reduced, depth and attitude kept
    ATTITUDE = 2  # SATURATION_ATTITUDE: depth/attitude scaled too, yaw dropped


def allocation_rows(alpha_rad: float, x_bar_m: float, y_bar_m: float) -> np.ndarray:
    """Rows Z, K, M, N of B(alpha) (15), a 4x4 matrix (N and N m per N of thrust)."""
    c, s = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array(
        [
            [c, c, c, c],                                          # Z (heave force)
            [-c * y_bar_m, -c * y_bar_m, c * y_bar_m, c * y_bar_m],  # K (roll torque)
            [c * x_bar_m, -c * x_bar_m, -c * x_bar_m, c * x_bar_m],  # M (pitch torque)
            [s * y_bar_m, -s * y_bar_m, s * y_bar_m, -s * y_bar_m],  # N (yaw torque)
        ]
    )


@dataclass(frozen=True)
class Allocation:
    """Result of one allocation: achieved wrench (N, N m), thrusts of thrusters 1-4 (N), saturation code."""

    wrench: tuple[float, float, float, float]
    thrust: tuple[float, float, float, float]
    saturation: Saturation


class Allocator:
    """Allocate a wrench to four thrusts within the thrust limits.

    ``limits_n`` is (F_rev, F_fwd): the largest reverse and forward thrust (N, both > 0).
    Runs once per sample, so the 4x4 arithmetic is plain Python.
    """

    def __init__(self, rows: np.ndarray, limits_n: tuple[float, float]):
        self.rows = np.asarray(rows, dtype=float)
        if self.rows.shape != (4, 4) or abs(np.linalg.det(self.rows)) < 1e-12:
            raise ValueError(f"allocation rows: expected an invertible 4x4 matrix, got {self.rows!r}")
        self.inverse = np.linalg.inv(self.rows)
        self._columns = [tuple(float(v) for v in column) for column in self.inverse.T]   # B_r^-1 e_j
        self.lower, self.upper = -float(limits_n[0]), float(limits_n[1])
        if not (self.lower < 0.0 < self.upper):
            raise ValueError(f"thrust limits: expected (F_rev > 0, F_fwd > 0) N, got {limits_n!r}")

    def thrusts(self, wrench) -> np.ndarray:
        """Unlimited thrusts f = B_r^-1 w (N)."""
        return self.inverse @ np.asarray(wrench, dtype=float)

    def allocate(self, wrench) -> Allocation:
        """Thrusts within the limits, yaw given up first (see the module doc)."""
        try:
            f_z, tau_x, tau_y, tau_z = (float(v) for v in wrench)
        except (TypeError, ValueError):
            f_z = tau_x = tau_y = tau_z = math.nan
        isfinite = math.isfinite
        if not (isfinite(f_z) and isfinite(tau_x) and isfinite(tau_y) and isfinite(tau_z)):
            raise ValueError(f"wrench: expected 4 finite values [F_Z, tau_X, tau_Y, tau_Z], got {wrench!r}")
        w = (f_z, tau_x, tau_y, tau_z)
        c0, c1, c2, c3 = self._columns
        f_attitude = tuple(f_z * c0[i] + tau_x * c1[i] + tau_y * c2[i] for i in range(4))
        f_yaw = (tau_z * c3[0], tau_z * c3[1], tau_z * c3[2], tau_z * c3[3])
        f = (f_attitude[0] + f_yaw[0], f_attitude[1] + f_yaw[1], f_attitude[2] + f_yaw[2], f_attitude[3] + f_yaw[3])
        if self._feasible(f):
            return Allocation(w, f, Saturation.NONE)
        if self._feasible(f_attitude):
            s = self._largest_scale(f_attitude, f_yaw)
            return Allocation((w[0], w[1], w[2], s * w[3]), tuple(a + s * y for a, y in zip(f_attitude, f_yaw)),
                              Saturation.YAW)
        s = self._largest_scale((0.0,) * 4, f_attitude)
        return Allocation((s * w[0], s * w[1], s * w[2], 0.0), tuple(s * a for a in f_attitude), Saturation.ATTITUDE)

    def _feasible(self, f) -> bool:
        eps = 1e-9
        return min(f) >= self.lower - eps and max(f) <= self.upper + eps

    def _largest_scale(self, base, direction) -> float:
        """Largest s in [0, 1] with lower <= base + s direction <= upper (base feasible)."""
        s = 1.0
        for b, d in zip(base, direction):
            if d > 0.0:
                s = min(s, (self.upper - b) / d)
            elif d < 0.0:
                s = min(s, (self.lower - b) / d)
        return max(0.0, s)


class ThrustCurve:
    """The inverse T200 curve: thrust (N) -> rotor speed (rpm) -> esc.RawCommand value.

    Thrust F = K_f n|n| forward and K_r n|n| in reverse (the plant's model), so
    n = sign(F) sqrt(|F| / K); the command for that speed comes from the shared
    T200 curve (bench.t200.command_from_rpm), which jumps over the ESC's dead band.
    """

    def __init__(self, plant: Mapping[str, float], esc: Mapping[str, float]):
        self.K_f, self.K_r = float(plant["K_f"]), float(plant["K_r"])
        self.esc = dict(esc)
        self.curve = t200.Curve(self.esc)
        n_fwd, n_rev = self.curve.rpm(1.0), self.curve.rpm(-1.0)
        self.limits_n = (self.K_r * n_rev**2, self.K_f * n_fwd**2)

    def rpm(self, thrust_n: float) -> float:
        """Signed rotor speed (rpm) that produces ``thrust_n`` (N)."""
        k = self.K_f if thrust_n >= 0.0 else self.K_r
        return math.copysign(math.sqrt(abs(thrust_n) / k), thrust_n)

    def raw(self, thrusts_n) -> tuple[int, ...]:
        """esc.RawCommand values (-8191..8191) for thrusts in N; 0 N gives 0."""
        return tuple(self.curve.raw(self.rpm(f)) for f in thrusts_n)
