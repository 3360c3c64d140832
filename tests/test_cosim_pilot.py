"""The scripted pilot's grasp: how close it brings the gripper, and how it re-aims after a miss."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.cosim.pilot import ScriptedPilot
from bench.scenario import scenarios_dir
from bench.scenario.loader import load


def pilot(name: str, seed: int = 1) -> ScriptedPilot:
    s = load(scenarios_dir() / f"{name}.toml")
    return ScriptedPilot(s, 0.1, lambda holding: (1.0, -1.0), np.random.default_rng(seed), 1.0)


@pytest.mark.parametrize("name, tolerance_m", [("ball", ScriptedPilot.POSITION_TOL_M), ("bottle", 0.025),
                                               ("plant", 0.03)])
def test_the_pilot_closes_only_with_the_gripper_within_what_it_can_catch(name, tolerance_m):
    p = pilot(name)
    assert p.grasp_tol_m == pytest.approx(tolerance_m)
    assert p.grasp_tol_m <= p.s.object.capture_radius_m


def _spread(p: ScriptedPilot, try_number: int, n: int = 4000) -> float:
    p.try_number = try_number
    misses = [math.hypot(ax - p.object_xy[0], ay - p.object_xy[1]) for ax, ay in (p._new_aim() for _ in range(n))]
    return math.sqrt(sum(m * m for m in misses) / (2 * n))         # 1 sigma per axis


def test_after_a_miss_the_pilot_aims_closer():
    p = pilot("bottle")
    sigma = p.p.aim_error_m
    assert _spread(p, 1) == pytest.approx(sigma, rel=0.05)
    for retry in (2, 5):
        assert _spread(p, retry) == pytest.approx(sigma * ScriptedPilot.RETRY_AIM_FACTOR, rel=0.05)
