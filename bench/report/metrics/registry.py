"""The metric registry: name -> function(telemetry, **params) -> float, with its unit.

A scenario bound names its metric (``metric = "rmse_depth_m"``), states its
unit (checked against :func:`metric_units`) and may give parameters;
:func:`evaluate` finds the function and checks them.  Modules register their
metrics with the :func:`metric` decorator.
"""
from __future__ import annotations

import inspect
from typing import Callable, Mapping

from bench.report.telemetry import Telemetry

MetricFunction = Callable[..., float]

#: name -> metric function(telemetry, **params) -> float.
METRICS: dict[str, MetricFunction] = {}
#: name -> unit of the metric's value ("1" for counts, flags and fractions).
UNITS: dict[str, str] = {}


def metric(name: str, unit: str) -> Callable[[MetricFunction], MetricFunction]:
    """Register a metric function under ``name`` (a scenario bound's ``metric``) with its ``unit``."""

    def register(func: MetricFunction) -> MetricFunction:
        if name in METRICS:
            raise ValueError(f"metric {name!r} is already registered by {METRICS[name].__qualname__}")
        METRICS[name], UNITS[name] = func, unit
        return func

    return register


def metric_units() -> dict[str, str]:
    """Every registered metric with its unit, e.g. ``{"rmse_depth_m": "m", ...}``."""
    return dict(UNITS)


def lookup(name: str) -> MetricFunction:
    """The function of metric ``name``; KeyError naming the known metrics otherwise."""
    try:
        return METRICS[name]
    except KeyError:
        raise KeyError(f"unknown metric {name!r}; known metrics: {', '.join(sorted(METRICS))}") from None


def parameters(name: str) -> dict[str, object]:
    """The parameters metric ``name`` accepts with their defaults (``inspect.Parameter.empty``: required)."""
    signature = inspect.signature(lookup(name))
    return {p.name: p.default for p in list(signature.parameters.values())[1:]}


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
