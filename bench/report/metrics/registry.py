"""The metric registry: name -> function(telemetry, **params) -> float.

A scenario bound names its metric (``metric = "rmse_depth_m"``) and may give
parameters; :func:`evaluate` finds the function and checks them.  Modules
register their metrics with the :func:`metric` decorator.
"""
from __future__ import annotations

import inspect
from typing import Callable

from bench.report.telemetry import Telemetry

MetricFunction = Callable[..., float]

#: name -> metric function(telemetry, **params) -> float.
METRICS: dict[str, MetricFunction] = {}


def metric(name: str) -> Callable[[MetricFunction], MetricFunction]:
    """Register a metric function under ``name`` (a scenario bound's ``metric``)."""

    def register(func: MetricFunction) -> MetricFunction:
        if name in METRICS:
            raise ValueError(f"metric {name!r} is already registered by {METRICS[name].__qualname__}")
        METRICS[name] = func
        return func

    return register


def parameters(name: str) -> dict[str, object]:
    """The parameters metric ``name`` accepts, with their defaults."""
    signature = inspect.signature(lookup(name))
    return {p.name: p.default for p in list(signature.parameters.values())[1:]}


def lookup(name: str) -> MetricFunction:
    """The function of metric ``name``; KeyError naming the known metrics otherwise."""
    try:
        return METRICS[name]
    except KeyError:
        raise KeyError(f"unknown metric {name!r}; known metrics: {', '.join(sorted(METRICS))}") from None


def evaluate(telemetry: Telemetry, name: str, **params) -> float:
    """The value of metric ``name`` with its parameters, as a float.

    Raises KeyError for an unknown name and TypeError for parameters the
    metric does not take, both naming what is accepted.
    """
    func = lookup(name)
    try:
        inspect.signature(func).bind(telemetry, **params)
    except TypeError as exc:
        accepted = ", ".join(parameters(name)) or "no parameters"
        raise TypeError(f"metric {name!r}: {exc}; it accepts: {accepted}") from None
    return float(func(telemetry, **params))
