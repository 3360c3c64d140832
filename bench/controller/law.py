"""The control law (21) for one decoupled subsystem, and the optional reference model.

    tau = k x_d - (K_p e + K_v e') - K_m e'',     e = x - x_d          (21)

with h_m(s) = K_m (Section 4).  The yaw error is wrapped to (-pi, pi].  Without a
reference model the reference is a step (x_d' = x_d'' = 0), which is what the
design of Algorithm 1 assumes, so steps show the predicted overshoot and settling
time.  With one, x_d, x_d', x_d'' come from a critically damped second-order filter
of the pilot's setpoint (natural frequency ``omega_ref``, rad/s) that smooths steps.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from bench.controller.gains import Gains


def wrap_angle(angle_rad: float) -> float:
    """The angle in (-pi, pi] (rad)."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True)
class Reference:
    """Desired x_d, x_d', x_d'' of one subsystem (SI: m or rad, per s, per s^2)."""

    x: float
    x_dot: float = 0.0
    x_ddot: float = 0.0


class ReferenceModel:
    """Critically damped second-order reference filter x_d'' = w^2 (r - x_d) - 2 w x_d'.

    Stepped on the sample timestamps with the exact discretisation of the double
    pole (held setpoint).  ``omega_ref`` in rad/s; ``wrap`` for yaw (the setpoint is
    taken on the branch nearest the filter state).
    """

    def __init__(self, omega_ref: float, *, wrap: bool = False):
        if not omega_ref > 0.0:
            raise ValueError(f"reference model: omega_ref={omega_ref!r}; expected > 0 rad/s")
        self.omega = omega_ref
        self.wrap = wrap
        self.t_s: float | None = None
        self.x: float | None = None
        self.v = 0.0

    def reset(self, x: float) -> None:
        """Start from rest at x (the measured state when the controller becomes active)."""
        self.t_s, self.x, self.v = None, x, 0.0

    def update(self, t_s: float, setpoint: float) -> Reference:
        w = self.omega
        if self.x is None:
            self.x = setpoint
        if self.t_s is None:
            self.t_s = t_s
        target = self.x + wrap_angle(setpoint - self.x) if self.wrap else setpoint
        dt = t_s - self.t_s
        if dt > 0.0:
            # exact solution of the double pole at -w with the setpoint held over dt
            e0, v0 = self.x - target, self.v
            ex = math.exp(-w * dt)
            self.x = target + (e0 + (v0 + w * e0) * dt) * ex
            self.v = (v0 - w * (v0 + w * e0) * dt) * ex
            self.t_s = t_s
        acc = w * w * (target - self.x) - 2.0 * w * self.v
        x = wrap_angle(self.x) if self.wrap else self.x
        return Reference(x, self.v, acc)


class AxisLaw:
    """Eq. (21) for one subsystem with the gains of Algorithm 1.

    ``acceleration_feedback`` False drops the -K_m e'' term and keeps K_p, K_v
    (the ablation of Section 4's inner loop).  ``bias`` is an optional constant
    feedforward (N or N m), e.g. the buoyancy compensation of depth; 0 is the paper.
    """

    def __init__(self, gains: Gains, *, wrap: bool = False, acceleration_feedback: bool = True, bias: float = 0.0):
        self.gains = gains
        self.wrap = wrap
        self.acceleration_feedback = acceleration_feedback
        self.bias = bias

    def error(self, x: float, x_d: float) -> float:
        """e = x - x_d, wrapped to (-pi, pi] for yaw."""
        return wrap_angle(x - x_d) if self.wrap else x - x_d

    def __call__(self, x: float, x_dot: float, x_ddot: float, ref: Reference) -> float:
        """Generalised force (N or N m) of (21) for the state (x, x', x'') and reference."""
        g = self.gains
        e = self.error(x, ref.x)
        e_dot = x_dot - ref.x_dot
        tau = g.k * ref.x - (g.K_p * e + g.K_v * e_dot) + self.bias   # feedforward and PD of (21)
        if self.acceleration_feedback:
            tau -= g.K_m * (x_ddot - ref.x_ddot)                     # h_m(s) = K_m of (21)
        return tau
