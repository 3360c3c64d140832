"""Helpers of the FMU, twin and physics tests (the FMU itself is the ``fmu_path`` fixture of conftest.py)."""
from __future__ import annotations

import numpy as np

from bench import params
from bench.fmu import OUTPUTS, Plant

PLANT = params.load().values("plant")


def neutral(**overrides: float) -> dict[str, float]:
    """Plant parameters with neutral buoyancy (rho V = m) and the floor far away, plus overrides."""
    p = {"volume": PLANT["m"] / PLANT["rho"], "floor_depth": 1000.0}
    p.update(overrides)
    return p


def run(plant: Plant, seconds: float, h: float = 0.01) -> np.ndarray:
    """Step the plant for `seconds`; the outputs after every step, one row each (OUTPUTS order)."""
    n = round(seconds / h)
    rows = np.empty((n, len(OUTPUTS)))
    for k in range(n):
        plant.do_step(h)
        rows[k] = plant.outputs.values
    return rows


def col(rows: np.ndarray, name: str) -> np.ndarray:
    return rows[:, OUTPUTS.index(name)]
