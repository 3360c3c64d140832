"""Metrics of a run, computed from the recorded telemetry only.

Every value a scenario bound can ask for is a function
``f(telemetry, **params) -> float`` registered by name in :data:`METRICS`
(see :mod:`.registry`); :func:`evaluate` looks one up and checks its
parameters.  :mod:`.tracking` holds the depth and attitude metrics,
:mod:`.procedure` those of the grasp procedure.  :func:`summary_metrics` is
the ``metrics`` block of ``summary.json``.
"""
from __future__ import annotations

import math
from dataclasses import asdict
from typing import Mapping

from bench.report.metrics.registry import METRICS, UNITS, evaluate, lookup, metric, metric_units, parameters
from bench.report.metrics.tracking import (
    TRACKED, ReferenceStep, StepResponse, Tracked, reference_steps, rmse, step_responses, tracked,
    tracking_error, wrap_angle,
)
from bench.report.metrics.procedure import (
    downward_speed_mps, first_grasp_index, first_release_index, floor_contact_force_N, plant_values,
)
from bench.report.telemetry import Telemetry

__all__ = [
    "METRICS", "UNITS", "evaluate", "lookup", "metric", "metric_units", "parameters", "summary_metrics",
    "TRACKED", "Tracked", "tracked", "ReferenceStep", "StepResponse", "reference_steps", "rmse", "step_responses",
    "tracking_error", "wrap_angle", "downward_speed_mps", "first_grasp_index", "first_release_index",
    "floor_contact_force_N", "plant_values", "json_safe",
]

#: The metrics of summary.json besides ``rmse`` and ``depth_steps``: those without required parameters.
SUMMARY_METRICS = (
    "max_overshoot_pct", "max_settling_time_s", "max_abs_depth_error_m", "max_depth_m", "grasp_tries",
    "grasp_time_s", "floor_impact_speed_mps", "max_floor_force_N", "saturation_fraction",
    "max_stage_saturation_fraction", "stages_reached", "duration_s",
)


def json_safe(value):
    """``value`` with every non-finite float (nan: undefined, inf: never settled) as None, for JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def summary_metrics(telemetry: Telemetry, context: Mapping[str, float] | None = None) -> dict:
    """The ``metrics`` block of summary.json: ``rmse`` per axis, the depth step responses and
    every metric of :data:`SUMMARY_METRICS` with its default parameters.

    ``context``: the scenario's [plant] overrides (see :func:`evaluate`).  Ready
    for ``json.dumps(..., allow_nan=False)``: undefined values are None.
    """
    result: dict = {
        "rmse": {TRACKED[axis].signal: evaluate(telemetry, f"rmse_{TRACKED[axis].signal}", context)
                 for axis in ("depth", "pitch", "roll", "yaw")},
        "depth_steps": [asdict(step) for step in step_responses(telemetry, "depth")],
    }
    result.update({name: evaluate(telemetry, name, context) for name in SUMMARY_METRICS})
    return json_safe(result)
