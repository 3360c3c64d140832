"""Tracking metrics: RMS error, overshoot and settling of depth and attitude, (21).

Which samples count: the paper compares tests by the RMS error of the whole
test (Section 6), so tracking metrics use every sample of stages 1-4
(Section 5.1) and none of the pre-roll (stage 0) by default; ``stages`` and
``until_release_plus_s`` choose another window, ``exclude_after_step_s``
optionally leaves out that many seconds after each reference step.
Tracking uses the true state of the plant (``depth_m``, ``roll_rad`` ...) by
default; ``signal = "sensed"`` uses what the sensors reported instead, as the
paper's Section 6 does (:mod:`.signals`).

Undefined values are ``nan`` (e.g. the overshoot of a run without reference
steps), so a bound on them fails rather than passing vacuously.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bench.metrics.registry import declare, metric
from bench.metrics.signals import series, sensor_port, window
from bench.telemetry.table import PROCEDURE, Telemetry


@dataclass(frozen=True)
class Tracked:
    """One tracked degree of freedom: true and measured signal, reference, angle wrapping, unit."""

    signal: str
    measured: str
    reference: str
    wraps: bool
    unit: str


#: The four controlled degrees of freedom of (21): depth z and the Euler angles phi, theta, psi.
TRACKED = {
    "depth": Tracked("depth_m", "sensor_depth_m", "ref_depth_m", False, "m"),
    "roll": Tracked("roll_rad", "ahrs_roll_rad", "ref_roll_rad", False, "rad"),
    "pitch": Tracked("pitch_rad", "ahrs_pitch_rad", "ref_pitch_rad", False, "rad"),
    "yaw": Tracked("yaw_rad", "ahrs_yaw_rad", "ref_yaw_rad", True, "rad"),
}

declare("axis", kind=str, choices=tuple(TRACKED), doc="the tracked degree of freedom")


# ---------------------------------------------------------------- building blocks
def tracked(axis: str) -> Tracked:
    """The :data:`TRACKED` entry of ``axis``; KeyError naming the axes otherwise."""
    try:
        return TRACKED[axis]
    except KeyError:
        raise KeyError(f"unknown axis {axis!r}; expected one of {', '.join(TRACKED)}") from None


def wrap_angle(angle_rad: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into (-pi, pi] (rad)."""
    return np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=float), 2.0 * np.pi)


def rmse(signal: np.ndarray, reference: np.ndarray, mask: np.ndarray | None = None, wrap: bool = False) -> float:
    """Root mean square of ``signal - reference`` over ``mask`` (unit of the signal).

    With ``wrap`` the error is an angle difference wrapped into (-pi, pi].
    nan when no sample is selected.
    """
    error = np.asarray(signal, dtype=float) - np.asarray(reference, dtype=float)
    if wrap:
        error = wrap_angle(error)
    if mask is not None:
        error = error[mask]
    return float(np.sqrt(np.mean(error**2))) if error.size else math.nan


def signal_of(telemetry: Telemetry, axis: str, signal: str = "true",
              port_b: tuple[float, float, float] | None = None) -> np.ndarray:
    """The tracked signal of ``axis``: the true state, or the sensed one (:func:`.signals.series`)."""
    dof = tracked(axis)
    return series(telemetry, dof.signal, dof.measured, signal, port_b)


def tracking_error(
    telemetry: Telemetry,
    axis: str,
    *,
    signal: str = "true",
    stages: tuple[int, ...] = PROCEDURE,
    until_release_plus_s: float | None = None,
    exclude_after_step_s: float = 0.0,
    step_threshold: float = 0.0,
    port_b: tuple[float, float, float] | None = None,
) -> np.ndarray:
    """Error signal minus reference of one axis of :data:`TRACKED` on the counted samples.

    ``signal``: "true" or "sensed" (``port_b``: the depth sensor port in {b}, m, for the sensed depth).
    Samples count when in the :func:`.signals.window` of ``stages`` and ``until_release_plus_s``, and not
    within ``exclude_after_step_s`` seconds after a reference change larger than ``step_threshold``
    (unit of the axis).  Angle errors of yaw are wrapped.
    """
    dof = tracked(axis)
    error = signal_of(telemetry, axis, signal, port_b) - telemetry[dof.reference]
    if dof.wraps:
        error = wrap_angle(error)
    mask = window(telemetry, stages, until_release_plus_s)
    if exclude_after_step_s > 0.0:
        t = telemetry.time_s
        for step in reference_steps(telemetry, dof.reference, step_threshold, wraps=dof.wraps, stages=stages):
            mask &= ~((t >= t[step.start]) & (t < t[step.start] + exclude_after_step_s))
    return error[mask]


@dataclass(frozen=True)
class ReferenceStep:
    """A change of a reference: samples ``start`` (first changed) .. ``end`` (final value reached),
    response window up to ``window_end`` (exclusive: the next change or the end of the recording)."""

    start: int
    end: int
    window_end: int
    initial: float
    final: float
    size: float


def reference_steps(
    telemetry: Telemetry,
    reference: str,
    threshold: float,
    *,
    merge_s: float = 1.0,
    wraps: bool = False,
    stages: tuple[int, ...] = PROCEDURE,
) -> list[ReferenceStep]:
    """Changes of column ``reference`` of at least ``threshold`` (its unit) that start in ``stages``.

    Changes less than ``merge_s`` seconds apart are one step (a pilot ramping
    the reference), from the value before the first to the value after the last.
    """
    ref = telemetry[reference]
    t = telemetry.time_s
    delta = np.diff(ref)
    if wraps:
        delta = wrap_angle(delta)
    changed = np.flatnonzero(np.abs(delta) > 1e-12) + 1
    if changed.size == 0:
        return []
    gaps = np.flatnonzero(np.diff(t[changed]) >= merge_s)
    groups = np.split(changed, gaps + 1)
    in_stage = telemetry.stage_mask(stages)
    steps = []
    for i, group in enumerate(groups):
        start, end = int(group[0]), int(group[-1])
        window_end = int(groups[i + 1][0]) if i + 1 < len(groups) else len(t)
        size = float(np.sum(delta[start - 1:end]))
        if abs(size) >= threshold and abs(size) > 0.0 and in_stage[start]:
            steps.append(ReferenceStep(start, end, window_end, float(ref[start - 1]), float(ref[end]), size))
    return steps


#: a step's overshoot counts from the median of the last SETTLED_FRACTION of its window if the window is at
#: least SETTLED_MIN_S long (s), else from the new reference (see StepResponse)
SETTLED_FRACTION, SETTLED_MIN_S = 0.2, 10.0


@dataclass(frozen=True)
class StepResponse:
    """Response to one reference step: when (s), from/to (unit of the axis), overshoot (%), settling (s).

    ``overshoot_pct``: largest excursion beyond the final value, in percent of
    the step size (0 when the response never passes it).  ``settling_time_s``:
    from the start of the step until the response stays within
    ``band_fraction`` x |size| of the new reference for the rest of the window;
    inf when it has not settled before the next step.  The overshoot is counted
    from where the response settles, as a step response's overshoot is defined (a
    controller without integral action settles off the reference: Sec. 6.2.1,
    "constant error between the signals"): in a window of at least
    ``SETTLED_MIN_S``, the peak before its last ``SETTLED_FRACTION`` beyond the
    median of that last part; in a shorter one, the peak beyond the new reference.
    """

    start_s: float
    initial: float
    final: float
    size: float
    overshoot_pct: float
    peak_s: float
    settling_time_s: float


def step_responses(
    telemetry: Telemetry,
    axis: str = "depth",
    *,
    threshold: float = 0.2,
    merge_s: float = 1.0,
    band_fraction: float = 0.05,
    signal: str = "true",
    stages: tuple[int, ...] = PROCEDURE,
    port_b: tuple[float, float, float] | None = None,
) -> list[StepResponse]:
    """Overshoot and settling of every reference step of ``axis`` at least ``threshold`` large,
    on the true or the sensed ``signal``."""
    dof = tracked(axis)
    t = telemetry.time_s
    y = signal_of(telemetry, axis, signal, port_b)
    responses = []
    for step in reference_steps(telemetry, dof.reference, threshold, merge_s=merge_s,
                                wraps=dof.wraps, stages=stages):
        window = slice(step.start, step.window_end)
        error = y[window] - step.final
        if dof.wraps:
            error = wrap_angle(error)
        beyond = np.sign(step.size) * error
        peak_end = len(beyond)
        if t[step.window_end - 1] - t[step.start] >= SETTLED_MIN_S:     # settled off the reference: from there
            peak_end -= max(1, int(len(beyond) * SETTLED_FRACTION))
            beyond = beyond - float(np.median(beyond[peak_end:]))
        k = int(np.argmax(beyond[:peak_end]))
        overshoot = max(0.0, float(beyond[k])) / abs(step.size) * 100.0
        outside = np.flatnonzero(np.abs(error) > band_fraction * abs(step.size))
        if outside.size == 0:
            settling = 0.0
        elif outside[-1] + 1 < len(error):
            settling = float(t[step.start + outside[-1] + 1] - t[step.start])
        else:
            settling = math.inf
        responses.append(StepResponse(float(t[step.start]), step.initial, step.final, step.size,
                                      overshoot, float(t[step.start + k]), settling))
    return responses


# ---------------------------------------------------------------- tracking metrics
# Every tracking metric takes ``signal`` ("true" by default, "sensed": the paper's Section 6) and those on
# the sensed depth the port position sensor_x/y/z (the scenario's [plant] by default); the RMS and largest
# errors take the window ``stages`` (default 1-4) and ``until_release_plus_s`` (default: to the end).
Stages = tuple[int, ...]


@metric("rmse_depth_m", "m")
def rmse_depth_m(telemetry: Telemetry, signal: str = "true", stages: Stages = PROCEDURE,
                 until_release_plus_s: float | None = None, exclude_after_step_s: float = 0.0,
                 sensor_x: float | None = None, sensor_y: float | None = None, sensor_z: float | None = None) -> float:
    """RMS depth error (m), depth - ref_depth_m, over the window (paper, sensed: 0.0432 m for the ball).

    ``signal``: the true depth or the sensed one (the body origin's, from the pressure and the sensed
    attitude); ``exclude_after_step_s``: leave out that many seconds after each depth reference step of
    0.2 m or more.
    """
    return rmse(tracking_error(telemetry, "depth", signal=signal, stages=stages,
                               until_release_plus_s=until_release_plus_s, exclude_after_step_s=exclude_after_step_s,
                               step_threshold=0.2, port_b=sensor_port(sensor_x, sensor_y, sensor_z)), 0.0)


@metric("rmse_roll_rad", "rad")
def rmse_roll_rad(telemetry: Telemetry, signal: str = "true", stages: Stages = PROCEDURE,
                  until_release_plus_s: float | None = None) -> float:
    """RMS roll error phi - phi_ref (rad) over the window (paper, sensed: 0.0407 rad for the ball)."""
    return rmse(tracking_error(telemetry, "roll", signal=signal, stages=stages,
                               until_release_plus_s=until_release_plus_s), 0.0)


@metric("rmse_pitch_rad", "rad")
def rmse_pitch_rad(telemetry: Telemetry, signal: str = "true", stages: Stages = PROCEDURE,
                   until_release_plus_s: float | None = None) -> float:
    """RMS pitch error theta - theta_ref (rad) over the window (paper, sensed: 0.0133 rad for the ball)."""
    return rmse(tracking_error(telemetry, "pitch", signal=signal, stages=stages,
                               until_release_plus_s=until_release_plus_s), 0.0)


@metric("rmse_yaw_rad", "rad")
def rmse_yaw_rad(telemetry: Telemetry, signal: str = "true", stages: Stages = PROCEDURE,
                 until_release_plus_s: float | None = None) -> float:
    """RMS yaw error psi - psi_ref wrapped into (-pi, pi] (rad) over the window (paper, sensed: 0.3474 rad)."""
    return rmse(tracking_error(telemetry, "yaw", signal=signal, stages=stages,
                               until_release_plus_s=until_release_plus_s), 0.0)


@metric("max_abs_depth_error_m", "m")
def max_abs_depth_error_m(telemetry: Telemetry, signal: str = "true", stages: Stages = PROCEDURE,
                          until_release_plus_s: float | None = None, exclude_after_step_s: float = 0.0,
                          sensor_x: float | None = None, sensor_y: float | None = None,
                          sensor_z: float | None = None) -> float:
    """Largest |depth - ref_depth_m| (m) over the window, optionally leaving out
    ``exclude_after_step_s`` seconds after each depth step of 0.2 m or more; nan without samples."""
    error = tracking_error(telemetry, "depth", signal=signal, stages=stages, until_release_plus_s=until_release_plus_s,
                           exclude_after_step_s=exclude_after_step_s, step_threshold=0.2,
                           port_b=sensor_port(sensor_x, sensor_y, sensor_z))
    return float(np.max(np.abs(error))) if error.size else math.nan


@metric("max_overshoot_pct", "%")
def max_overshoot_pct(telemetry: Telemetry, axis: str = "depth", threshold: float = 0.2,
                      merge_s: float = 1.0, signal: str = "true", sensor_x: float | None = None,
                      sensor_y: float | None = None, sensor_z: float | None = None,
                      stages: Stages = PROCEDURE) -> float:
    """Largest overshoot (% of the step size) over the reference steps of ``axis`` of at least
    ``threshold`` (m or rad) that start in ``stages`` (default 1-4), on ``signal``; nan without such a
    step (paper: about 20 % for 0.5 m)."""
    steps = step_responses(telemetry, axis, threshold=threshold, merge_s=merge_s, signal=signal,
                           port_b=sensor_port(sensor_x, sensor_y, sensor_z), stages=tuple(stages))
    return max((s.overshoot_pct for s in steps), default=math.nan)


@metric("max_settling_time_s", "s")
def max_settling_time_s(telemetry: Telemetry, axis: str = "depth", threshold: float = 0.2,
                        band_fraction: float = 0.05, signal: str = "true", sensor_x: float | None = None,
                        sensor_y: float | None = None, sensor_z: float | None = None) -> float:
    """Longest settling time (s) into +-band_fraction x step of the final value over the steps of
    ``axis``, on ``signal``; inf if one did not settle before the next step, nan without steps."""
    steps = step_responses(telemetry, axis, threshold=threshold, band_fraction=band_fraction, signal=signal,
                           port_b=sensor_port(sensor_x, sensor_y, sensor_z))
    return max((s.settling_time_s for s in steps), default=math.nan)


@metric("reference_step_count", "1")
def reference_step_count(telemetry: Telemetry, axis: str = "depth", threshold: float = 0.2) -> float:
    """Number of reference steps of ``axis`` at least ``threshold`` (m or rad) large in stages 1-4."""
    dof = tracked(axis)
    return float(len(reference_steps(telemetry, dof.reference, threshold, wraps=dof.wraps)))


@metric("max_depth_m", "m")
def max_depth_m(telemetry: Telemetry) -> float:
    """Deepest true depth of the body origin (m) in stages 1-4; nan without samples."""
    depth = telemetry.depth_m[telemetry.stage_mask()]
    return float(np.max(depth)) if depth.size else math.nan
