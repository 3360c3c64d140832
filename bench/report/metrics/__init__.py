"""Metrics of a run, computed from the recorded telemetry only.

Every value a scenario bound can ask for is a function
``f(telemetry, **params) -> float`` registered by name in :data:`METRICS`
(see :mod:`.registry`); :func:`evaluate` looks one up and checks its
parameters.  :mod:`.tracking` holds the depth and attitude metrics,
:mod:`.procedure` those of the grasp procedure.  :func:`summary_metrics` is
the ``metrics`` block of ``summary.json``.
"""
from __future__ import annotations

from dataclasses import asdict

from bench.report.metrics.registry import METRICS, evaluate, lookup, metric, parameters
from bench.report.metrics.tracking import (
    TRACKED, ReferenceStep, StepResponse, Tracked, reference_steps, rmse, step_responses, tracked,
    tracking_error, wrap_angle,
)
from bench.report.metrics.procedure import (
    downward_speed_mps, first_grasp_index, first_release_index, floor_contact_force_N,
)
from bench.report.telemetry import Telemetry

__all__ = [
    "METRICS", "evaluate", "lookup", "metric", "parameters", "summary_metrics",
    "TRACKED", "Tracked", "tracked", "ReferenceStep", "StepResponse", "reference_steps", "rmse", "step_responses",
    "tracking_error", "wrap_angle", "downward_speed_mps", "first_grasp_index", "first_release_index",
    "floor_contact_force_N",
]

#: The metrics of summary.json besides ``rmse`` and ``depth_steps``: those without required parameters.
SUMMARY_METRICS = (
    "max_overshoot_pct", "max_settling_time_s", "max_abs_depth_error_m", "max_depth_m", "grasp_tries",
    "grasp_time_s", "floor_impact_speed_mps", "max_floor_force_N", "saturation_fraction",
    "max_stage_saturation_fraction", "stages_reached", "duration_s",
)


def summary_metrics(telemetry: Telemetry) -> dict:
    """The ``metrics`` block of summary.json: ``rmse`` per axis, the depth step responses and
    every metric of :data:`SUMMARY_METRICS` with its default parameters (nan where undefined)."""
    result: dict = {
        "rmse": {TRACKED[axis].signal: evaluate(telemetry, f"rmse_{TRACKED[axis].signal}")
                 for axis in ("depth", "pitch", "roll", "yaw")},
        "depth_steps": [asdict(step) for step in step_responses(telemetry, "depth")],
    }
    result.update({name: evaluate(telemetry, name) for name in SUMMARY_METRICS})
    return result
