"""Metrics of a run, computed from the recorded telemetry only.

Every value a scenario bound can ask for is a function
``f(telemetry, **params) -> float`` registered by name in :data:`METRICS`
(see :mod:`.registry`); :func:`evaluate` looks one up and checks its
parameters.  :mod:`.tracking` holds the depth and attitude metrics (each on
the true or the sensed ``signal``, over a window of stages: :mod:`.signals`),
:mod:`.procedure` those of the grasp procedure.  :func:`summary_metrics` is
the ``metrics`` block of ``summary.json``.
"""
from __future__ import annotations

import math
from dataclasses import asdict
from typing import Mapping

from bench.metrics.registry import (
    METRICS, UNITS, Parameter, declare, evaluate, lookup, metric, metric_reference, metric_units, parameters,
)
from bench.metrics.signals import SIGNALS, sensed_depth_m, window
from bench.metrics.tracking import (
    TRACKED, ReferenceStep, StepResponse, Tracked, reference_steps, rmse, step_responses, tracked,
    tracking_error, wrap_angle,
)
from bench.metrics.procedure import (
    downward_speed_mps, first_grasp_index, first_release_index, floor_contact_force_N, plant_values,
)
from bench.telemetry.table import Telemetry

__all__ = [
    "METRICS", "UNITS", "Parameter", "declare", "evaluate", "lookup", "metric", "metric_reference", "metric_units",
    "parameters", "summary_metrics", "SIGNALS", "sensed_depth_m", "window",
    "TRACKED", "Tracked", "tracked", "ReferenceStep", "StepResponse", "reference_steps", "rmse", "step_responses",
    "tracking_error", "wrap_angle", "downward_speed_mps", "first_grasp_index", "first_release_index",
    "floor_contact_force_N", "plant_values", "json_safe",
]

#: The metrics of summary.json besides ``rmse`` and ``depth_steps``: those without required parameters.
SUMMARY_METRICS = (
    "max_overshoot_pct", "max_settling_time_s", "max_abs_depth_error_m", "max_depth_m", "grasp_tries",
    "grasp_time_s", "floor_impact_speed_mps", "max_floor_force_N", "saturation_fraction",
    "max_stage_saturation_fraction", "stages_reached", "duration_s", "carry_distance_m",
)
#: And those that need the pilot's release point (``target_x_m``, ``target_y_m`` in the context of a run).
TARGET_METRICS = ("release_distance_m",)


def json_safe(value):
    """``value`` with every non-finite float (nan: undefined, inf: never settled) as None, for JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


#: What each block of summary.json's metrics is computed on (the ``signal`` of the tracking metrics).
#: The other metrics of the block are on the true state (their default ``signal``).
SIGNAL_OF_BLOCKS = {"rmse": "true", "rmse_sensed": "sensed", "depth_steps": "true"}
SENSED_COLUMNS = ("sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad")


def summary_metrics(telemetry: Telemetry, context: Mapping[str, float] | None = None) -> dict:
    """The ``metrics`` block of summary.json: ``rmse`` per axis on the true state, ``rmse_sensed`` on the
    sensed signals (both stages 1-4), ``signals`` (what each block is computed on), the depth step
    responses and every metric of :data:`SUMMARY_METRICS` with its default parameters (and of
    :data:`TARGET_METRICS` when the context holds the pilot's release point).

    ``context``: the scenario's [plant] overrides (see :func:`evaluate`).  Ready
    for ``json.dumps(..., allow_nan=False)``: undefined values are None.
    """
    axes = [TRACKED[axis].signal for axis in ("depth", "pitch", "roll", "yaw")]
    result: dict = {
        "rmse": {name: evaluate(telemetry, f"rmse_{name}", context) for name in axes},
        "rmse_sensed": {name: evaluate(telemetry, f"rmse_{name}", context, signal="sensed")
                        if telemetry.has(*SENSED_COLUMNS) else math.nan for name in axes},
        "signals": dict(SIGNAL_OF_BLOCKS),
        "depth_steps": [asdict(step) for step in step_responses(telemetry, "depth")],
    }
    result.update({name: evaluate(telemetry, name, context) for name in SUMMARY_METRICS})
    if context and {"target_x_m", "target_y_m"} <= set(context):
        result.update({name: evaluate(telemetry, name, context) for name in TARGET_METRICS})
    return json_safe(result)
