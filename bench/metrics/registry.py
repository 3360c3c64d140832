"""The metric registry: name -> function(telemetry, **params) -> float, with its unit and its parameters.

A scenario bound names its metric (``metric = "rmse_depth_m"``), states its
unit (checked against :func:`metric_units`) and may give parameters
(``params = { signal = "sensed" }``), each checked when the scenario loads
against :func:`parameters`: its kind (from the function's annotation, or a
shared declaration made with :func:`declare`), range and choices.
:func:`evaluate` finds the function and checks the parameters it gets.
Modules register their metrics with the :func:`metric` decorator.
"""
from __future__ import annotations

import inspect
import types
import typing
from typing import Any, Callable, Mapping, NamedTuple

from bench.telemetry.table import Telemetry
from bench.tomlwrite import value as toml_value

MetricFunction = Callable[..., float]

#: name -> metric function(telemetry, **params) -> float.
METRICS: dict[str, MetricFunction] = {}
#: name -> unit of the metric's value ("1" for counts, flags and fractions).
UNITS: dict[str, str] = {}
#: parameter name -> what every metric taking a parameter of that name accepts (see :func:`declare`).
DECLARED: dict[str, dict[str, Any]] = {}


class Parameter(NamedTuple):
    """One parameter of a metric: its default (``inspect.Parameter.empty``: required) and what it accepts.

    ``kind`` is float, int, bool, str or ``"list"`` (a list of numbers), as the rules of
    :mod:`bench.scenario.schema` spell them; ``integers``: a list of whole numbers; ``describes``: a
    bound on the metric names the parameter's value in its text (what the value is computed on).
    """

    name: str
    default: Any
    kind: Any
    unit: str = ""
    choices: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    integers: bool = False
    describes: bool = False     # a bound on the metric says its value (the signal, the window)
    doc: str = ""

    def describe(self) -> str:
        """``name = default  kind (unit)  # doc`` for ``bench list --keys``."""
        if self.default is inspect.Parameter.empty:
            default = "(required; or from the scenario)"
        elif self.default is None:
            default = "(unset)"
        else:
            default = "= " + toml_value(self.default, short=True)
        kind = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(
            self.kind, "a list of whole numbers" if self.integers else "a list of numbers")
        limits = [f">= {self.minimum:g}"] if self.minimum is not None else []
        limits += [f"<= {self.maximum:g}"] if self.maximum is not None else []
        limits += ["one of " + ", ".join(repr(c) for c in self.choices)] if self.choices else []
        text = " ".join([kind, *limits]) + (f" ({self.unit})" if self.unit else "")
        return f"{self.name} {default}   {text}" + (f"  # {self.doc}" if self.doc else "")


def metric(name: str, unit: str) -> Callable[[MetricFunction], MetricFunction]:
    """Register a metric function under ``name`` (a scenario bound's ``metric``) with its ``unit``."""

    def register(func: MetricFunction) -> MetricFunction:
        if name in METRICS:
            raise ValueError(f"metric {name!r} is already registered by {METRICS[name].__qualname__}")
        METRICS[name], UNITS[name] = func, unit
        return func

    return register


def declare(name: str, **accepts: Any) -> None:
    """Declare what a parameter called ``name`` accepts in every metric that takes one:
    ``kind``, ``unit``, ``choices``, ``minimum``, ``maximum``, ``integers``, ``doc`` (as :class:`Parameter`)."""
    unknown = set(accepts) - {"kind", "unit", "choices", "minimum", "maximum", "integers", "describes", "doc"}
    if unknown:
        raise TypeError(f"declare({name!r}): unknown fields {sorted(unknown)}")
    DECLARED[name] = accepts


def metric_units() -> dict[str, str]:
    """Every registered metric with its unit, e.g. ``{"rmse_depth_m": "m", ...}``."""
    return dict(UNITS)


def lookup(name: str) -> MetricFunction:
    """The function of metric ``name``; KeyError naming the known metrics otherwise."""
    try:
        return METRICS[name]
    except KeyError:
        raise KeyError(f"unknown metric {name!r}; known metrics: {', '.join(sorted(METRICS))}") from None


def _kind(annotation: Any, default: Any) -> Any:
    """float, int, bool, str or "list" from a parameter's annotation (or its default's type)."""
    if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union:
        annotation = next((a for a in typing.get_args(annotation) if a is not type(None)), float)
    if annotation is tuple or typing.get_origin(annotation) in (tuple, list):
        return "list"
    if annotation in (float, int, bool, str):
        return annotation
    return type(default) if isinstance(default, (float, int, bool, str)) else float


def parameters(name: str) -> dict[str, Parameter]:
    """The parameters metric ``name`` accepts, by name: default (``inspect.Parameter.empty``: required),
    kind, unit, choices and range (:class:`Parameter`)."""
    signature = inspect.signature(lookup(name), eval_str=True)
    out = {}
    for p in list(signature.parameters.values())[1:]:
        declared = DECLARED.get(p.name, {})
        kind = declared.get("kind") or _kind(p.annotation, p.default)
        out[p.name] = Parameter(p.name, p.default, kind, **{k: v for k, v in declared.items() if k != "kind"})
    return out


def metric_reference() -> list[str]:
    """``bench list --keys``, the metrics a bound may name: unit, first line of the doc, every parameter."""
    lines = ["  metrics (metric = NAME, unit = its unit, params = { ... }):"]
    for name in sorted(METRICS):
        doc = " ".join((inspect.getdoc(METRICS[name]) or "").split("\n\n")[0].split())
        lines.append(f"  {name} ({UNITS[name]})" + (f"   {doc}" if doc else ""))
        lines += [f"      {p.describe()}" for p in parameters(name).values()]
    return lines


def evaluate(telemetry: Telemetry, name: str, context: Mapping[str, float] | None = None, **params) -> float:
    """The value of metric ``name`` with its parameters, as a float.

    ``context`` holds values of the run that some metrics need, by parameter
    name (e.g. the scenario's [plant] overrides such as ``floor_depth``); each
    metric gets those it accepts, unless ``params`` gives them.  Raises
    KeyError for an unknown name and TypeError for parameters the metric does
    not take, both naming what is accepted.
    """
    func = lookup(name)
    accepted = parameters(name)
    merged = {k: v for k, v in (context or {}).items() if k in accepted}
    merged.update(params)
    try:
        inspect.signature(func).bind(telemetry, **merged)
    except TypeError as exc:
        raise TypeError(f"metric {name!r}: {exc}; it accepts: {', '.join(accepted) or 'no parameters'}") from None
    return float(func(telemetry, **merged))

