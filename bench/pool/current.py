"""``[pool.current]``: the pool's recirculation and the robot's own thruster wash reflected by the boundary.

Recirculation: three first-order Gauss-Markov forces in {n} (north, east, down), of standard
deviations sigma_n, sigma_e, sigma_d and one correlation time (assumed: a pool's filter
return and the water the robot has set moving turn over in tens of seconds).

Wash: the jets of the four thrusters, reflected by the walls and the floor, come back as a
turbulent force that grows near them (assumed: e-folding with the distance d to the boundary,
the pool 4 m x 2 m centred on {n}'s origin and [plant].floor_depth deep):

    F_wash,i = f (|F_1| + |F_2| + |F_3| + |F_4|) exp(-d_i / l) g_i(t)

d_x = 2 m - |x|, d_y = 1 m - |y|, d_z = floor_depth - z, and g_i three unit Gauss-Markov
processes of the wash's correlation time (its eddies).  Both act at the body origin.
"""
from __future__ import annotations

import math
from typing import Mapping

from ..scenario.loader import POOL_LENGTH_M, POOL_WIDTH_M
from ..scenario.pool.water import Current
from .frames import Motion
from .noise import GaussMarkov, stream


class CurrentModel:
    """Recirculation plus wash, for one run (``add`` each step)."""

    name = "current"

    def __init__(self, spec: Current, plant: Mapping[str, float], seed: int, h_s: float):
        self.spec = spec
        sigmas = (spec.north_std_N, spec.east_std_N, spec.down_std_N)
        self.flow = (GaussMarkov(sigmas, spec.time_s, h_s, stream(seed, self.name, "flow"), channels=3)
                     if max(sigmas) > 0 else None)
        self.wash = (GaussMarkov(1.0, spec.wash_time_s, h_s, stream(seed, self.name, "wash"), channels=3)
                     if spec.wash_fraction > 0 else None)
        self.half_length_m, self.half_width_m = POOL_LENGTH_M / 2, POOL_WIDTH_M / 2
        self.floor_depth_m = plant["floor_depth"]

    def wash_scale(self, m: Motion) -> tuple[float, float, float]:
        """f * sum |F_i| * exp(-d / l) along x, y, z: the wash's standard deviation there (N)."""
        thrust = m.thrust
        total = self.spec.wash_fraction * (abs(thrust[0]) + abs(thrust[1]) + abs(thrust[2]) + abs(thrust[3]))
        inv = -1.0 / self.spec.wash_length_m
        dx, dy, dz = self.half_length_m - abs(m.x), self.half_width_m - abs(m.y), self.floor_depth_m - m.z
        return (total * math.exp(inv * (dx if dx > 0.0 else 0.0)), total * math.exp(inv * (dy if dy > 0.0 else 0.0)),
                total * math.exp(inv * (dz if dz > 0.0 else 0.0)))

    def add(self, t: float, h: float, m: Motion, acc: list[float]) -> None:
        if self.flow is not None:
            fx, fy, fz = self.flow.step()
            acc[0] += fx
            acc[1] += fy
            acc[2] += fz
        if self.wash is not None:
            gx, gy, gz = self.wash.step()
            sx, sy, sz = self.wash_scale(m)
            acc[0] += sx * gx
            acc[1] += sy * gy
            acc[2] += sz * gz
