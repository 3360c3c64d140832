"""Bounds declared in a scenario, OpenHTF-style: limits up front, checked when built.

A bound names a metric (computed by ``bench.metrics`` from the recorded
telemetry only), its unit, a ``max`` and/or ``min``, and the metric's parameters
(``params = { signal = "sensed", until_release_plus_s = 20.0 }``).  It is
validated when the scenario loads; it is evaluated after the run into a
:class:`BoundResult`, whose text says what the metric was computed on (the
values of the parameters that describe it: the signal, the window).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Mapping

from .schema import Rule, ScenarioError, check_value, parse, rule


@dataclass(frozen=True)
class Bound:
    """``min <= metric(telemetry, **params) <= max`` (either side may be absent)."""

    name: str = field(metadata=rule(str))
    metric: str = field(metadata=rule(str))
    unit: str = field(metadata=rule(str))
    max: float | None = field(default=None, metadata=rule(float))
    min: float | None = field(default=None, metadata=rule(float))
    doc: str = field(default="", metadata=rule(str))
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    #: What the metric is computed on, from the effective parameters: "signal = sensed, stages = [1, 2, 3, 4]".
    about: str = ""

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
        doc = f"{b.doc} [{b.about}]" if b.doc and b.about else b.doc or (f"[{b.about}]" if b.about else "")
        return {"name": b.name, "metric": b.metric, "value": value, "limit": b.limit,
                "comparator": b.comparator, "unit": b.unit, "passed": self.passed, "doc": doc,
                "params": {k: list(v) if isinstance(v, tuple) else v for k, v in b.params.items()}}


#: A bound parameter without a metric to check it against: a number, a string, true/false or a list of numbers.
def _plain_parameter(value: Any, path: str, key: str) -> Any:
    for kind in (float, str, bool, "list"):
        try:
            return check_value(value, Rule(kind), path, key)
        except ScenarioError:
            pass
    raise ScenarioError(path, key, "a number, a string, true or false, or a list of numbers", value)


def _metric_parameter(value: Any, p: Any, path: str, key: str) -> Any:
    """``value`` checked against the metric's parameter ``p`` (a bench.metrics.Parameter)."""
    checked = check_value(value, Rule(p.kind, p.unit, minimum=p.minimum, maximum=p.maximum, choices=p.choices),
                          path, key)
    if p.integers and any(v != int(v) for v in checked):
        raise ScenarioError(path, key, "a list of whole numbers", value)
    return tuple(int(v) for v in checked) if p.integers else checked


def _about(accepted: Mapping[str, Any], params: Mapping[str, Any]) -> str:
    """The effective values of the parameters that describe the metric (given, else their default)."""
    parts = []
    for name, p in accepted.items():
        if getattr(p, "describes", False):
            value = params.get(name, p.default)
            if value is not None:
                value = list(value) if isinstance(value, tuple) else value
                parts.append(f"{name} = {value}")
    return ", ".join(parts)


def parse_bound(table: Any, path: str, where: str, metric_units: Mapping[str, str],
                metric_parameters=None) -> Bound:
    """Build and validate one ``[[bounds]]`` table against the known metrics and their units."""
    if not isinstance(table, Mapping):
        raise ScenarioError(path, where, "a table", table)
    plain = {k: v for k, v in table.items() if k != "params"}
    params = table.get("params", {})
    if not isinstance(params, Mapping):
        raise ScenarioError(path, f"{where}.params", "a table of numbers", params)
    checked = {k: _plain_parameter(v, path, f"{where}.params.{k}") for k, v in params.items()}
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
        if all(hasattr(p, "kind") for p in accepted.values()):
            checked = {k: _metric_parameter(params[k], accepted[k], path, f"{where}.params.{k}") for k in params}
            bound = replace(bound, params=MappingProxyType(checked), about=_about(accepted, checked))
    if bound.min is None and bound.max is None:
        raise ScenarioError(path, where, "a bound with max, min or both")
    if bound.min is not None and bound.max is not None and bound.min > bound.max:
        raise ScenarioError(path, f"{where}.min", f"min <= max ({bound.max:g})", bound.min)
    return bound
