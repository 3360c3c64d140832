"""The behaviours the paper describes, measured on one run's recording.

Each function takes the run's :class:`~bench.telemetry.table.Telemetry` and its
``summary.json`` (a dict) and returns one number (nan when the run does not show the
situation, e.g. no depth step).  Signals are the robot's own sensors (``sensor_depth_m``,
``ahrs_*``), as the paper's figures are.
"""
from __future__ import annotations

import math
from typing import Callable, Mapping, NamedTuple

import numpy as np

from ..telemetry.table import Telemetry

STEP_SIZE_M = (0.3, 0.8)        # "each change in the reference of almost 0.5 m" (6.1.1)
CONSTANT_REF_MIN_S = 20.0       # a constant reference: held at least this long ...
SETTLE_S = 10.0                 # ... counted from this long after it was set
NOISE_WINDOW_S = 1.0            # pitch noise: what a 1 s moving mean does not explain
#: s, when the paper's robot took each object.  The ball's: "Before the 120 s mark, the robot did not
#: carry the ball, but after that time, the robot had the ball mass as its load mass" (6.1.1): the
#: grasp at the 120 s mark (not before it: until then the robot did not carry the ball).
GRASP_TIME_S = {"ball": 120.0, "bottle": 700.0, "plant": 630.0}


def _procedure(t: Telemetry) -> np.ndarray:
    return t.stage_mask()


def depth_overshoot_pct(t: Telemetry, summary: Mapping) -> float:
    """Median overshoot (%) of the depth reference changes of about 0.5 m (6.1.1: ~20 %)."""
    steps = (summary.get("metrics") or {}).get("depth_steps") or []
    values = [s["overshoot_pct"] for s in steps
              if STEP_SIZE_M[0] <= abs(s.get("size") or 0.0) <= STEP_SIZE_M[1] and s.get("overshoot_pct") is not None]
    return float(np.median(values)) if values else math.nan


def _constant_windows(ref: np.ndarray, time_s: np.ndarray) -> list[tuple[int, int]]:
    if len(ref) == 0:                   # a run that recorded no procedure (it ended at the start)
        return []
    change = np.flatnonzero(np.abs(np.diff(ref)) > 1e-9) + 1
    starts, ends = np.r_[0, change], np.r_[change, len(ref)]
    out = []
    for s, e in zip(starts, ends):
        if time_s[e - 1] - time_s[s] >= CONSTANT_REF_MIN_S:
            s2 = int(np.searchsorted(time_s, time_s[s] + SETTLE_S))
            if e - s2 > 1:
                out.append((s2, e))
    return out


def depth_oscillation_m(t: Telemetry, summary: Mapping) -> float:
    """Largest peak-to-peak depth (sensed) at a constant reference, after settling (6.1.1: 'reached 0.1 m')."""
    mask = _procedure(t)
    ref, z, time_s = t.ref_depth_m[mask], t.sensor_depth_m[mask], t.time_s[mask]
    spans = [float(np.ptp(z[s:e])) for s, e in _constant_windows(ref, time_s)]
    return max(spans) if spans else math.nan


def roll_offset_held_rad(t: Telemetry, summary: Mapping) -> float:
    """Mean roll error (sensed - reference) while the object is held (7.2: a negative offset)."""
    held = t.payload_attached > 0.5
    if not held.any():
        return math.nan
    return float(np.mean(t.ahrs_roll_rad[held] - t.ref_roll_rad[held]))


def pitch_noise_rad(t: Telemetry, summary: Mapping) -> float:
    """99.9th percentile of |pitch - its 1 s moving mean| (sensed) (6.1.2: 'approximately 0.08 radians')."""
    mask = _procedure(t)
    theta = t.ahrs_pitch_rad[mask]
    if not t.dt_s > 0.0:                # fewer than two rows: a run that ended at its start
        return math.nan
    n = max(1, int(round(NOISE_WINDOW_S / t.dt_s)))
    if len(theta) <= n:
        return math.nan
    mean = np.convolve(theta, np.ones(n) / n, mode="same")
    return float(np.percentile(np.abs(theta - mean)[n:-n], 99.9))


def yaw_reference_correlation(t: Telemetry, summary: Mapping) -> float:
    """Correlation of the sensed yaw with its reference (6.2.2: 'no relationship with the reference')."""
    mask = _procedure(t)
    psi, ref = np.unwrap(t.ahrs_yaw_rad[mask]), t.ref_yaw_rad[mask]
    if len(psi) < 2 or np.std(ref) < 1e-9 or np.std(psi) < 1e-9:
        return math.nan
    return float(np.corrcoef(psi, ref)[0, 1])


def grasp_tries(t: Telemetry, summary: Mapping) -> float:
    value = summary.get("grasp_tries")
    return math.nan if value is None else float(value)


def grasp_time_s(t: Telemetry, summary: Mapping) -> float:
    value = (summary.get("metrics") or {}).get("grasp_time_s")
    return math.nan if value is None else float(value)


def takeoff_saturation(t: Telemetry, summary: Mapping) -> float:
    """Fraction of the take-off stage (3) with the thrust saturated (7.4: the plant's thrusters 'did not
    have enough power to reach the reference')."""
    stage3 = t.stage_mask((3,))
    if not stage3.any() or "saturation" not in t:
        return math.nan
    return float(np.mean(t.saturation[stage3] > 0.5))


class Behaviour(NamedTuple):
    """One described behaviour: how to measure it on a run, what the paper says, and how to judge it."""

    name: str
    unit: str
    measure: Callable[[Telemetry, Mapping], float]
    paper: Mapping[str, str]            # object -> what the paper says (text)
    judge: Callable[[Mapping[str, float]], bool | None]     # medians per object -> present as described?
    how: str                            # the judgement in words


def _within(value: float, target: float, low: float = 1 / 3, high: float = 3.0) -> bool:
    return math.isfinite(value) and low * target <= value <= high * target


BEHAVIOURS: tuple[Behaviour, ...] = (
    Behaviour("depth overshoot on ~0.5 m changes", "%", depth_overshoot_pct,
              {"ball": "~20 % (6.1.1)"},
              lambda m: _within(m.get("ball", math.nan), 20.0), "ball median within x[1/3, 3] of 20 %"),
    Behaviour("depth oscillation at constant reference (peak to peak)", "m", depth_oscillation_m,
              {"ball": "reached 0.1 m (6.1.1)"},
              lambda m: _within(m.get("ball", math.nan), 0.1), "ball median within x[1/3, 3] of 0.1 m"),
    Behaviour("pitch noise magnitude", "rad", pitch_noise_rad,
              {"ball": "~0.08 rad (6.1.2)"},
              lambda m: _within(m.get("ball", math.nan), 0.08), "ball median within x[1/3, 3] of 0.08 rad"),
    Behaviour("roll offset while holding the object", "rad", roll_offset_held_rad,
              {"ball": "negative (6.1.2)", "bottle": "negative (6.2.2)",
               "plant": "negative (6.3.2), CoM leftward (7.2)"},
              lambda m: all(m.get(o, math.nan) < 0 for o in ("ball", "bottle", "plant")), "negative for all three"),
    Behaviour("yaw / reference correlation", "1", yaw_reference_correlation,
              {"bottle": "'no relationship with the reference' (6.2.2)", "ball": "changes not significant (6.1.2)"},
              lambda m: math.isfinite(m.get("bottle", math.nan)) and m["bottle"] < 0.5, "bottle median < 0.5"),
    Behaviour("grasp tries", "1", grasp_tries,
              {"bottle": "4 (6.2)", "plant": "4 (6.3)"},
              lambda m: all(2 <= m.get(o, math.nan) <= 8 for o in ("bottle", "plant")), "bottle and plant 2-8"),
    Behaviour("time of the grasp", "s", grasp_time_s,
              {"ball": "~120 s (6.1.1)", "bottle": "~700 s (6.2.1)", "plant": "~630 s (6.3.1)"},
              lambda m: all(_within(m.get(o, math.nan), t, 0.7, 1.3) for o, t in GRASP_TIME_S.items()),
              "each within x[0.7, 1.3]"),
    Behaviour("thrust saturated on take-off (fraction of stage 3)", "1", takeoff_saturation,
              {"plant": "'did not have enough power to reach the reference' (7.4)"},
              lambda m: m.get("plant", math.nan) >= 0.05 and m.get("plant", 0) > m.get("ball", 0),
              "plant >= 5 % and above the ball"),
)
