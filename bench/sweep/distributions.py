"""Monte Carlo distributions and grid ranges of a sweep file, each a small frozen dataclass.

A ``[vary]`` entry is a table with ``dist`` (a name of :data:`DISTRIBUTIONS`)
and that distribution's parameters; a ``[grid]`` entry is a list of values or
a range table (``start``, ``stop`` and ``num`` or ``step``).  With
``relative = true`` a drawn value multiplies the key's base value (``plant.m``
+-20 %: ``{ dist = "uniform", min = 0.8, max = 1.2, relative = true }``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from ..scenario.schema import ScenarioError, check_value, rule


@dataclass(frozen=True)
class Uniform:
    min: float = 0.0
    max: float = 1.0

    def check(self) -> str | None:
        return None if self.min < self.max else "min < max"

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.min, self.max))


@dataclass(frozen=True)
class Normal:
    mean: float = 0.0
    std: float = 1.0

    def check(self) -> str | None:
        return None if self.std > 0 else "std > 0"

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.normal(self.mean, self.std))


@dataclass(frozen=True)
class TruncatedNormal:
    """A normal distribution kept to [min, max] (rejection sampling)."""

    mean: float = 0.0
    std: float = 1.0
    min: float = -math.inf
    max: float = math.inf

    def check(self) -> str | None:
        if not (self.std > 0 and self.min < self.max):
            return "std > 0 and min < max"
        if self.max < self.mean - 4 * self.std or self.min > self.mean + 4 * self.std:
            return "[min, max] within 4 std of the mean (else almost every draw is rejected)"
        return None

    def sample(self, rng: np.random.Generator) -> float:
        while True:                # at least ~3e-5 acceptance by check(): ends
            x = float(rng.normal(self.mean, self.std))
            if self.min <= x <= self.max:
                return x


@dataclass(frozen=True)
class LogNormal:
    """``exp(N(log median, sigma))``: positive, median ``median``."""

    median: float = 1.0
    sigma: float = 0.1

    def check(self) -> str | None:
        return None if self.median > 0 and self.sigma > 0 else "median > 0 and sigma > 0"

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.lognormal(math.log(self.median), self.sigma))


@dataclass(frozen=True)
class Choice:
    values: tuple = ()

    def check(self) -> str | None:
        return None if self.values else "a non-empty list 'values'"

    def sample(self, rng: np.random.Generator) -> Any:
        return self.values[int(rng.integers(len(self.values)))]


#: ``dist = NAME`` -> its class (the table's other keys are the class's fields).
DISTRIBUTIONS: dict[str, type] = {"uniform": Uniform, "normal": Normal, "truncnormal": TruncatedNormal,
                                  "lognormal": LogNormal, "choice": Choice}


@dataclass(frozen=True)
class Draw:
    """One ``[vary]`` entry: a distribution, and whether it scales the base value."""

    dist: Any
    relative: bool = False


def parse_draw(table: Any, path: str, key: str) -> Draw:
    """A ``[vary]`` entry, or ScenarioError naming ``key``."""
    if not isinstance(table, Mapping) or table.get("dist") not in DISTRIBUTIONS:
        raise ScenarioError(path, key, "a table with dist = " + " | ".join(repr(d) for d in DISTRIBUTIONS),
                            table.get("dist") if isinstance(table, Mapping) else table)
    cls = DISTRIBUTIONS[table["dist"]]
    params = {k: v for k, v in table.items() if k not in ("dist", "relative")}
    names = {f.name for f in fields(cls)}
    for name, value in params.items():
        if name not in names:
            raise ScenarioError(path, f"{key}.{name}", f"a parameter of {table['dist']}: " + ", ".join(sorted(names)))
        if cls is Choice:
            if not isinstance(value, list):
                raise ScenarioError(path, f"{key}.{name}", "a list of values", value)
        elif not isinstance(value, (int, float)) or isinstance(value, bool) or math.isnan(value):
            raise ScenarioError(path, f"{key}.{name}", "a number", value)
    dist = cls(**{k: tuple(v) if isinstance(v, list) else float(v) for k, v in params.items()})
    problem = dist.check()
    if problem:
        raise ScenarioError(path, key, f"{table['dist']} parameters with {problem}", table)
    relative = table.get("relative", False)
    if not isinstance(relative, bool):
        raise ScenarioError(path, f"{key}.relative", "true or false", relative)
    return Draw(dist, relative)


RANGE_RULES = {"start": rule(float)["rule"], "stop": rule(float)["rule"],
               "num": rule(int, minimum=2, maximum=10_000)["rule"],
               "step": rule(float, minimum=0.0, exclusive_minimum=True)["rule"]}


def grid_values(entry: Any, path: str, key: str) -> tuple:
    """A ``[grid]`` entry (a list, or a range table) as the tuple of its values."""
    if isinstance(entry, list):
        if not entry:
            raise ScenarioError(path, key, "a non-empty list of values or a range table {start, stop, num | step}",
                                entry)
        return tuple(entry)
    if not isinstance(entry, Mapping):
        raise ScenarioError(path, key, "a list of values or a range table {start, stop, num | step}", entry)
    for name in entry:
        if name not in RANGE_RULES:
            raise ScenarioError(path, f"{key}.{name}", "one of start, stop, num, step (a range)")
    for name in ("start", "stop"):
        if name not in entry:
            raise ScenarioError(path, f"{key}.{name}", "a number (a range needs start and stop)")
    if ("num" in entry) == ("step" in entry):
        raise ScenarioError(path, key, "a range with exactly one of num or step", dict(entry))
    values = {name: check_value(v, RANGE_RULES[name], path, f"{key}.{name}") for name, v in entry.items()}
    start, stop = values["start"], values["stop"]
    if "num" in values:
        return tuple(float(x) for x in np.linspace(start, stop, values["num"]))
    n = int(math.floor(abs(stop - start) / values["step"] + 1e-9)) + 1
    if n > 10_000:
        raise ScenarioError(path, f"{key}.step", "a step giving at most 10000 values", values["step"])
    sign = 1.0 if stop >= start else -1.0
    return tuple(start + sign * i * values["step"] for i in range(n))


__all__ = ["DISTRIBUTIONS", "Draw", "parse_draw", "grid_values"]
