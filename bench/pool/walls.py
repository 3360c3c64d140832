"""``[pool.walls]``: the pool's four walls push back on a robot that reaches them.

The pool is 4 m x 2 m (Section 5), centred on {n}'s origin (``bench.scenario.loader``).  The
robot's plan is a disc of radius R about the body origin (its thrusters and their guards), so it
touches the wall x = +-L/2 once |x| > L/2 - R.  The wall is a spring-damper (Kelvin-Voigt) that
pushes and never pulls, at the penetration delta = |x| - (L/2 - R) >= 0 and its rate:

    F_x = -sign(x) max(0, k delta + c delta'),   delta' = sign(x) x'

and the same across, with y, W/2 and y'; (x', y') = eta_1' of (4).  The force acts in {n} at the
body origin, horizontal and through the disc's centre: no moment, no friction along the wall
(smooth tiles, assumed).  The walls hold the robot only: a held object that swings past them is
not stopped (not modelled).

The co-simulation holds the force over each step (it is computed from y(t_k)), so the wall is
soft: k = 200 N/m, critically damped for the robot's 9 kg in surge (c = 2 sqrt(k m) = 85 N s/m),
puts omega h = 0.05 at the 10 ms step; a pilot's newton against it sinks the guard 5 mm in.
"""
from __future__ import annotations

from typing import Mapping

from ..scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M
from ..scenario.pool.water import Walls
from .frames import Motion


def push_N(position_m: float, speed_mps: float, inner_m: float, k: float, c: float) -> float:
    """The wall's force along one axis (N, toward the inside) on a robot at ``position_m`` moving at
    ``speed_mps``, the walls at +-(``inner_m`` + R) and contact beyond +-``inner_m``."""
    if position_m > inner_m:
        return -max(0.0, k * (position_m - inner_m) + c * speed_mps)
    if position_m < -inner_m:
        return max(0.0, k * (-inner_m - position_m) - c * speed_mps)
    return 0.0


class WallsModel:
    """The walls' push for one run (``add`` each step)."""

    name = "walls"

    def __init__(self, spec: Walls, plant: Mapping[str, float], seed: int, h_s: float):
        self.spec = spec
        self.inner_m = (POOL_LENGTH_M / 2 - spec.hull_radius_m, POOL_WIDTH_M / 2 - spec.hull_radius_m)
        self.contact_s = 0.0                #: time in contact with a wall over the run (s)

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        inner_x, inner_y = self.inner_m
        if -inner_x <= m.x <= inner_x and -inner_y <= m.y <= inner_y:
            return
        k, c = self.spec.stiffness_N_per_m, self.spec.damping_N_s_per_m
        vx, vy, _ = m.velocity_n()
        acc[0] += push_N(m.x, vx, inner_x, k, c)
        acc[1] += push_N(m.y, vy, inner_y, k, c)
        self.contact_s += h
