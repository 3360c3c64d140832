"""Bounds declared in a scenario, OpenHTF-style: limits up front, checked when built.

A bound names a metric (computed by ``bench.report.metrics`` from the recorded
telemetry only), its unit, and a ``max`` and/or ``min``.  It is validated when
the scenario loads; it is evaluated after the run into a :class:`BoundResult`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

from .schema import ScenarioError, check_value, parse, rule


@dataclass(frozen=True)
class Bound:
    """``min <= metric(telemetry, **params) <= max`` (either side may be absent)."""

    name: str = field(metadata=rule(str))
    metric: str = field(metadata=rule(str))
    unit: str = field(metadata=rule(str))
    max: float | None = field(default=None, metadata=rule(float))
    min: float | None = field(default=None, metadata=rule(float))
    doc: str = field(default="", metadata=rule(str))
    params: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def comparator(self) -> str:
        if self.min is not None and self.max is not None:
            return "in"
        return "le" if self.max is not None else "ge"

    @property
    def limit(self) -> float | list[float]:
        if self.comparator == "in":
            return [self.min, self.max]
        return self.max if self.max is not None else self.min

    def check(self, value: float) -> bool:
        """True when ``value`` is within the bound (NaN never is)."""
        if value is None or math.isnan(value):
            return False
        return (self.max is None or value <= self.max) and (self.min is None or value >= self.min)

    def describe(self) -> str:
        if self.comparator == "in":
            return f"{self.min:g} <= {self.metric} <= {self.max:g} {self.unit}"
        op = "<=" if self.comparator == "le" else ">="
        return f"{self.metric} {op} {self.limit:g} {self.unit}"


@dataclass(frozen=True)
class BoundResult:
    """The verdict of one bound on one run (what reports and summary.json read)."""

    bound: Bound
    value: float
    passed: bool

    def as_dict(self) -> dict[str, Any]:
        b = self.bound
        value = None if self.value is None or math.isnan(self.value) else self.value
        return {"name": b.name, "metric": b.metric, "value": value, "limit": b.limit,
                "comparator": b.comparator, "unit": b.unit, "passed": self.passed, "doc": b.doc,
                "params": dict(b.params)}


def parse_bound(table: Any, path: str, where: str, metric_units: Mapping[str, str],
                metric_parameters=None) -> Bound:
    """Build and validate one ``[[bounds]]`` table against the known metrics and their units."""
    if not isinstance(table, Mapping):
        raise ScenarioError(path, where, "a table", table)
    plain = {k: v for k, v in table.items() if k != "params"}
    params = table.get("params", {})
    if not isinstance(params, Mapping):
        raise ScenarioError(path, f"{where}.params", "a table of numbers", params)
    checked = {k: check_value(v, rule(float)["rule"], path, f"{where}.params.{k}") for k, v in params.items()}
    bound = parse(Bound, plain, path, where, params=MappingProxyType(checked))
    if bound.metric not in metric_units:
        raise ScenarioError(path, f"{where}.metric", "one of " + ", ".join(sorted(metric_units)), bound.metric)
    if bound.unit != metric_units[bound.metric]:
        raise ScenarioError(path, f"{where}.unit", f"{metric_units[bound.metric]!r} (the unit of {bound.metric})",
                            bound.unit)
    if metric_parameters is not None:
        accepted = metric_parameters(bound.metric)
        for key in bound.params:
            if key not in accepted:
                raise ScenarioError(path, f"{where}.params.{key}",
                                    f"a parameter of {bound.metric}: {', '.join(accepted) or 'none'}")
    if bound.min is None and bound.max is None:
        raise ScenarioError(path, where, "a bound with max, min or both")
    if bound.min is not None and bound.max is not None and bound.min > bound.max:
        raise ScenarioError(path, f"{where}.min", f"min <= max ({bound.max:g})", bound.min)
    return bound
