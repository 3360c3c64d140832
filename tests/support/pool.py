"""Helpers of the pool-model tests: FMU outputs y for a given motion, scenarios with [pool.*] tables."""
from __future__ import annotations

from typing import Any, Mapping

from bench import params
from bench.fmu.variables import INDEX, OUTPUTS
from bench.scenario.loader import load
from bench.scenario.resolve import resolve_scenario

ROBOT = params.load()
PLANT = ROBOT.values("plant")
ESC = ROBOT.values("esc")


def outputs(**values: float) -> list[float]:
    """A sample y of the FMU outputs (OUTPUTS order), zero but for the named ones (x, z, u, thrust1, ...)."""
    y = [0.0] * len(OUTPUTS)
    for name, value in values.items():
        y[INDEX[name]] = float(value)
    return y


def scenario(name: str = "ball", pool: Mapping[str, Mapping[str, Any]] | None = None, **overrides: Any):
    """A shipped scenario with only the given [pool.*] models (each gets a source), plus --set overrides."""
    sets: dict[str, Any] = {"pool": {}}
    for model, keys in (pool or {}).items():
        sets["pool"][model] = {"source": "assumed: test", **keys}
    sets.update(overrides)
    return load(resolve_scenario(name), overrides=sets)
