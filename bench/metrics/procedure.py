"""Procedure metrics (Section 5.1): grasp tries, release position, carry distance, floor impact, saturation.

All from the recorded telemetry; undefined values are ``nan`` (e.g. the
release distance of a run that never released), so bounds on them fail.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from bench.params import load as load_parameters
from bench.metrics.registry import metric
from bench.telemetry.table import PROCEDURE, Telemetry


def downward_speed_mps(telemetry: Telemetry) -> np.ndarray:
    """Depth rate z-dot (m/s, positive down) from the body velocities: z row of R^T nu_1, (1) and (4)."""
    phi, theta = telemetry.roll_rad, telemetry.pitch_rad
    return (-np.sin(theta) * telemetry.u_mps
            + np.sin(phi) * np.cos(theta) * telemetry.v_mps
            + np.cos(phi) * np.cos(theta) * telemetry.w_mps)


def plant_values(**overrides: float | None) -> dict[str, float]:
    """[plant] of the packaged udrobot.toml with the given (non-None) overrides of a scenario."""
    plant = load_parameters().values("plant")
    unknown = sorted(set(overrides) - set(plant))
    if unknown:
        raise KeyError(f"not parameters of [plant] in udrobot.toml: {', '.join(unknown)}")
    plant.update({k: float(v) for k, v in overrides.items() if v is not None})
    return plant


def floor_contact_force_N(telemetry: Telemetry, plant: Mapping[str, float]) -> np.ndarray:
    """Floor reaction force proxy (N, >= 0) of every sample: floor_k d + floor_c d-dot while d > 0.

    d (m) is how far the skids are below the floor: z + skid_z cos(phi) cos(theta)
    - floor_depth (the z row of (1) applied to the point (0, 0, skid_z) of {b}),
    d-dot its rate from (1), (2), (4).  ``plant``: the [plant] values of the run
    (floor_depth, skid_z, floor_k, floor_c), see :func:`plant_values`.
    """
    phi, theta = telemetry.roll_rad, telemetry.pitch_rad
    lever = plant["skid_z"] * np.cos(phi) * np.cos(theta)
    depth = telemetry.z_m + lever - plant["floor_depth"]
    # d/dt of skid_z cos(phi) cos(theta), with phi-dot, theta-dot from the inverse of T(eta_2) of (2).
    phi_dot = telemetry.p_radps + np.tan(theta) * (np.sin(phi) * telemetry.q_radps + np.cos(phi) * telemetry.r_radps)
    theta_dot = np.cos(phi) * telemetry.q_radps - np.sin(phi) * telemetry.r_radps
    lever_dot = -plant["skid_z"] * (np.sin(phi) * np.cos(theta) * phi_dot + np.cos(phi) * np.sin(theta) * theta_dot)
    rate = downward_speed_mps(telemetry) + lever_dot
    force = plant["floor_k"] * depth + plant["floor_c"] * rate
    return np.where(depth > 0.0, np.maximum(force, 0.0), 0.0)


def first_grasp_index(telemetry: Telemetry) -> int | None:
    """Index of the first sample with the payload attached after it was not (grasp), or None."""
    rise, _ = telemetry.edges("payload_attached")
    return int(rise[0]) if rise.size else None


def first_release_index(telemetry: Telemetry) -> int | None:
    """Index of the first sample after the first grasp with the payload released, or None."""
    grasp = first_grasp_index(telemetry)
    _, fall = telemetry.edges("payload_attached")
    fall = fall[fall > grasp] if grasp is not None else fall[:0]
    return int(fall[0]) if fall.size else None


def released_object_index(telemetry: Telemetry, settle_s: float | None = None) -> int | None:
    """The sample where the released object is looked at: the last one, or ``settle_s`` seconds after the
    first release when given (clipped to the last sample); None if the object was never released."""
    k = first_release_index(telemetry)
    if k is None:
        return None
    t = telemetry.time_s
    return len(t) - 1 if settle_s is None else min(int(np.searchsorted(t, t[k] + settle_s)), len(t) - 1)


@metric("grasp_tries", "1")
def grasp_tries(telemetry: Telemetry) -> float:
    """Grasp try number (``try``) at the first capture (payload_attached 0 -> 1); nan if never captured.

    The paper needed 1 try for the ball and 4 for the bottle and the plant (Section 6).
    """
    k = first_grasp_index(telemetry)
    return float(telemetry["try"][k]) if k is not None else math.nan


@metric("grasp_time_s", "s")
def grasp_time_s(telemetry: Telemetry) -> float:
    """Simulated time (s) of the first capture; nan if never captured."""
    k = first_grasp_index(telemetry)
    return float(telemetry.time_s[k]) if k is not None else math.nan


@metric("release_distance_m", "m")
def release_distance_m(telemetry: Telemetry, target_x_m: float, target_y_m: float,
                       settle_s: float | None = None) -> float:
    """Horizontal distance (m) of the released object from the target point (target_x_m, target_y_m).

    The object position is taken at the last sample, or ``settle_s`` seconds
    after the first release when given (clipped to the last sample).  nan if
    the object was never released after a grasp.
    """
    at = released_object_index(telemetry, settle_s)
    if at is None:
        return math.nan
    return float(math.hypot(telemetry.object_x_m[at] - target_x_m, telemetry.object_y_m[at] - target_y_m))


@metric("carry_distance_m", "m")
def carry_distance_m(telemetry: Telemetry, settle_s: float | None = None) -> float:
    """Horizontal distance (m) the object was carried: from where it lay when first grasped to where
    it lies after the release (position as for ``release_distance_m``); nan if never released.

    Section 5.1, stage 4: "the pilot makes a decision about where to release the object"; "it was not
    necessary to complete any particular path".  So the procedure asks that the object be released
    elsewhere, not at a point planned before the test.
    """
    grasp, at = first_grasp_index(telemetry), released_object_index(telemetry, settle_s)
    if at is None:
        return math.nan
    return float(math.hypot(telemetry.object_x_m[at] - telemetry.object_x_m[grasp],
                            telemetry.object_y_m[at] - telemetry.object_y_m[grasp]))


@metric("release_in_zone", "1")
def release_in_zone(telemetry: Telemetry, target_x_m: float, target_y_m: float, radius_m: float,
                    settle_s: float | None = None) -> float:
    """1.0 when the released object lies within ``radius_m`` (m) of the target point, else 0.0
    (position as for ``release_distance_m``); nan if never released."""
    distance = release_distance_m(telemetry, target_x_m, target_y_m, settle_s)
    return math.nan if math.isnan(distance) else float(distance <= radius_m)


@metric("floor_impact_speed_mps", "m/s")
def floor_impact_speed_mps(telemetry: Telemetry, window_s: float = 0.05) -> float:
    """Largest downward speed z-dot (m/s) at a floor touchdown: over the ``window_s`` seconds up to
    and including each first contact sample (contact 0 -> 1), max over touchdowns; 0.0 without one."""
    rise, _ = telemetry.edges("contact")
    if rise.size == 0:
        return 0.0
    t, speed = telemetry.time_s, downward_speed_mps(telemetry)
    starts = np.searchsorted(t, t[rise] - window_s)
    return float(max(0.0, max(speed[s:k + 1].max() for s, k in zip(starts, rise))))


@metric("max_floor_force_N", "N")
def max_floor_force_N(telemetry: Telemetry, floor_depth: float | None = None, skid_z: float | None = None,
                      floor_k: float | None = None, floor_c: float | None = None) -> float:
    """Largest floor reaction force proxy (N) of :func:`floor_contact_force_N` over the recording;
    floor_depth (m), skid_z (m), floor_k (N/m), floor_c (N.s/m) override udrobot.toml [plant]
    (pass the scenario's [plant] as ``context`` to :func:`evaluate`)."""
    plant = plant_values(floor_depth=floor_depth, skid_z=skid_z, floor_k=floor_k, floor_c=floor_c)
    force = floor_contact_force_N(telemetry, plant)
    return float(force.max()) if force.size else math.nan


@metric("saturation_fraction", "1")
def saturation_fraction(telemetry: Telemetry, min_code: int = 1) -> float:
    """Fraction (0..1) of the samples of stages 1-4 with a saturation code >= ``min_code``
    (udrobot.ControllerStatus: 1 yaw reduced, 2 depth/attitude clipped); nan without samples."""
    saturated = telemetry.saturation[telemetry.stage_mask()] >= min_code
    return float(np.mean(saturated)) if saturated.size else math.nan


@metric("max_stage_saturation_fraction", "1")
def max_stage_saturation_fraction(telemetry: Telemetry, min_code: int = 1) -> float:
    """Largest per-stage fraction (0..1) of samples with saturation code >= ``min_code``, over
    stages 1-4 (the worst stage); nan without samples."""
    stage, saturated = telemetry.stage.astype(int), telemetry.saturation >= min_code
    fractions = [float(np.mean(saturated[stage == s])) for s in PROCEDURE if np.any(stage == s)]
    return max(fractions, default=math.nan)


@metric("stages_reached", "1")
def stages_reached(telemetry: Telemetry) -> float:
    """Highest stage number (0..4) recorded: 4 when the procedure got to carrying and releasing."""
    return float(telemetry.stage.max()) if len(telemetry) else 0.0


@metric("duration_s", "s")
def duration_s(telemetry: Telemetry) -> float:
    """Recorded simulated time span (s), first to last sample; 0.0 with fewer than two samples."""
    t = telemetry.time_s
    return float(t[-1] - t[0]) if len(t) > 1 else 0.0
