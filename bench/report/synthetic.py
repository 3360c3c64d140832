"""Synthetic runs with known properties, for the report's tests and benchmark.

Not a simulation of UDrobot: the responses are closed-form second-order step
responses (damping chosen for a given overshoot) along a scripted version of
the four-stage procedure of Section 5.1, so a test can check that the
metrics, plots and documents recover what was put in.  Real runs come from the
co-simulation master (bench.cosim).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from bench.canbus.ids import RAW_COMMAND_FULL_SCALE
from bench.params import load as load_parameters
from bench.metrics import evaluate, json_safe, summary_metrics
from bench.telemetry.table import COLUMNS, Telemetry

#: Script of the synthetic procedure on a 120 s time base (scaled to the duration):
#: (time s, stage, ref depth m, ref yaw rad).
_SCRIPT = (
    (0.0, 0, 0.3, 0.0), (5.0, 1, 0.8, 0.0), (17.0, 1, 1.3, 0.0), (29.0, 1, 1.8, 0.0),
    (40.0, 2, 1.8, 0.0), (65.0, 3, 1.2, 0.0), (71.0, 3, 1.2, 1.6), (77.0, 3, 0.7, 1.6),
    (83.0, 3, 0.7, 3.0), (89.0, 3, 0.7, 4.2), (100.0, 4, 0.9, 4.2), (114.0, 4, 0.6, 4.2),
)
_OBJECT_XY = (0.5, 0.3)
_TARGET_XY = (1.4, -0.5)
_START_XY = (-1.4, 0.0)


def damping_for_overshoot(overshoot: float) -> float:
    """Damping ratio zeta of a second-order system with the given step overshoot (fraction)."""
    log = math.log(overshoot)
    return -log / math.sqrt(math.pi**2 + log**2)


def step_response(t_s: np.ndarray, zeta: float, omega_n_radps: float) -> np.ndarray:
    """Unit step response of omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2), 0 before t = 0."""
    t = np.maximum(t_s, 0.0)
    omega_d = omega_n_radps * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * omega_n_radps * t)
    y = 1.0 - decay * (np.cos(omega_d * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(omega_d * t))
    return np.where(t_s >= 0.0, y, 0.0)


def _respond(t: np.ndarray, ref: np.ndarray, zeta: float, omega_n: float) -> np.ndarray:
    """Superposed step responses to a piecewise-constant reference."""
    y = np.full_like(t, ref[0])
    for k in np.flatnonzero(np.diff(ref)) + 1:
        y += (ref[k] - ref[k - 1]) * step_response(t - t[k], zeta, omega_n)
    return y


def _smoothstep(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def synthetic_telemetry(
    rng: np.random.Generator,
    *,
    duration_s: float = 120.0,
    dt_s: float = 0.01,
    overshoot: float = 0.2,
    grasp_tries: int = 2,
) -> Telemetry:
    """A scripted four-stage run of ``duration_s`` (s) sampled every ``dt_s`` (s).

    Depth follows its reference steps (0.5 m) with ``overshoot`` (fraction),
    the grasp succeeds at try ``grasp_tries``, the object is released near
    :data:`_TARGET_XY`.  ``rng`` adds sensor noise.
    """
    plant, esc = load_parameters().values("plant"), load_parameters().values("esc")
    scale = duration_s / 120.0
    t = np.arange(0.0, duration_s, dt_s)
    n = len(t)
    times = np.array([row[0] for row in _SCRIPT]) * scale
    k = np.searchsorted(times, t, side="right") - 1
    stage = np.array([row[1] for row in _SCRIPT])[k]
    ref_depth = np.array([row[2] for row in _SCRIPT])[k]
    ref_yaw = np.array([row[3] for row in _SCRIPT])[k]
    zeta, omega_n = damping_for_overshoot(overshoot), 1.2 / scale**0.5

    # Depth with the floor in the way: the skids touch it at floor_depth - skid_z.
    resting = plant["floor_depth"] - plant["skid_z"]
    depth = np.minimum(_respond(t, ref_depth, zeta, omega_n), resting + 0.002)
    contact = (depth >= resting).astype(float)
    yaw = _respond(t, ref_yaw, 0.6, omega_n)

    # Grasp tries in stage 2: close, (fail: open again), the last one captures.
    t2, t3 = times[4], times[5]
    tries = np.zeros(n)
    gripper_cmd = np.zeros(n)
    slot = (t3 - t2 - 2.0 * scale) / grasp_tries
    for i in range(grasp_tries):
        start = t2 + 1.0 * scale + i * slot
        tries[t >= start] = i + 1
        closing = (t >= start + 0.3 * slot) & ((t < start + 0.8 * slot) | (i == grasp_tries - 1))
        gripper_cmd[closing] = 1.0
    t_release = times[-1] - 2.0 * scale
    gripper_cmd[t >= t_release] = 0.0
    gripper_pos = np.clip(np.convolve(gripper_cmd, np.ones(100) / 100.0)[:n], 0.0, 1.0)
    t_grasp = t[np.argmax((gripper_pos > 0.99) & (tries == grasp_tries))]
    attached = ((t >= t_grasp) & (t < t_release)).astype(float)

    # Horizontal path: start -> object (stage 1), hold, object -> target (stage 4).
    s1, s4 = _smoothstep(t, times[1], times[3]), _smoothstep(t, times[10], t_release - 1.0 * scale)
    x = _START_XY[0] + (_OBJECT_XY[0] - _START_XY[0]) * s1 + (_TARGET_XY[0] - _OBJECT_XY[0]) * s4
    y = _START_XY[1] + (_OBJECT_XY[1] - _START_XY[1]) * s1 + (_TARGET_XY[1] - _OBJECT_XY[1]) * s4
    # Drone-like attitude (Section 5.1): the pilot pitches to move and rolls to side-step; the
    # response is second order plus a slow disturbance, and the load adds a roll offset (Section 6.1.2).
    moving = ((t >= times[1]) & (t < times[3])) | ((t >= times[10]) & (t < t_release - 1.0 * scale))
    ref_pitch = np.where(moving, -0.12, 0.0)
    ref_roll = np.where(moving & (t >= times[10]), 0.08, 0.0)
    kernel = np.exp(-np.arange(300) * dt_s / 0.8)
    wander = lambda sigma: np.convolve(rng.normal(0.0, sigma, n), kernel)[:n]  # noqa: E731
    pitch = _respond(t, ref_pitch, 0.5, 3.0) + wander(0.004)
    load = _smoothstep(t, t_grasp, t_grasp + 2.0) - _smoothstep(t, t_release, t_release + 2.0)
    roll = _respond(t, ref_roll, 0.5, 3.0) + wander(0.004) - 0.03 * load
    # Velocities in {b}: nu_1 = R_I^B(eta_2) eta_1-dot, (1) and (4) (small roll and pitch: yaw only).
    xd, yd, zd = np.gradient(x, t), np.gradient(y, t), np.gradient(depth, t)
    u, v = np.cos(yaw) * xd + np.sin(yaw) * yd, -np.sin(yaw) * xd + np.cos(yaw) * yd

    gz = plant["gripper_z"]
    falling = _smoothstep(t, t_release, t_release + 1.0 * scale)
    obj_x = np.where(t < t_grasp, _OBJECT_XY[0], np.where(t < t_release, x, x[np.searchsorted(t, t_release)]))
    obj_y = np.where(t < t_grasp, _OBJECT_XY[1], np.where(t < t_release, y, y[np.searchsorted(t, t_release)]))
    carried_z = depth + gz
    obj_z = np.where(t < t_grasp, 1.9, np.where(t < t_release, carried_z,
                     carried_z[np.searchsorted(t, t_release)] * (1 - falling) + 1.9 * falling))

    # Actuators: a PD-like command on the depth error shared by the four thrusters, plus attitude shares.
    unity = np.clip(0.25 + 0.9 * (ref_depth - depth) - 0.4 * zd, -1.0, 1.0)
    yaw_share = np.clip(0.3 * (ref_yaw - yaw), -0.3, 0.3)
    pitch_share, roll_share = 1.5 * (ref_pitch - pitch), 1.5 * (ref_roll - roll)
    signs = ((1, 1, 1), (-1, 1, -1), (1, -1, -1), (-1, -1, 1))  # (yaw, pitch, roll) per thruster
    cmd = [np.clip(unity + a * yaw_share + b * pitch_share + c * roll_share, -1.0, 1.0) for a, b, c in signs]
    rpm = [esc["n_max"] * c for c in cmd]
    thrust = [np.where(r >= 0, plant["K_f"], plant["K_r"]) * r * np.abs(r) for r in rpm]
    saturation = np.where(np.abs(unity) >= 1.0, 2.0, np.where(np.abs(yaw_share) >= 0.3, 1.0, 0.0))

    noise = lambda sigma: rng.normal(0.0, sigma, n)  # noqa: E731
    columns = {
        "time_s": t, "stage": stage, "try": tries,
        "ref_depth_m": ref_depth, "ref_roll_rad": ref_roll, "ref_pitch_rad": ref_pitch,
        "ref_yaw_rad": np.angle(np.exp(1j * ref_yaw)), "gripper_cmd": gripper_cmd,
        "x_m": x, "y_m": y, "z_m": depth, "roll_rad": roll, "pitch_rad": pitch,
        "yaw_rad": np.angle(np.exp(1j * yaw)), "u_mps": u, "v_mps": v, "w_mps": zd,
        "p_radps": np.gradient(roll, t), "q_radps": np.gradient(pitch, t), "r_radps": np.gradient(yaw, t),
        "depth_m": depth, "sensor_depth_m": depth + noise(0.002),
        "ahrs_roll_rad": roll + noise(0.002), "ahrs_pitch_rad": pitch + noise(0.002),
        "ahrs_yaw_rad": np.angle(np.exp(1j * (yaw + noise(0.002)))),
        "gyro_p_radps": np.gradient(roll, t) + noise(1e-3), "gyro_q_radps": np.gradient(pitch, t) + noise(1e-3),
        "gyro_r_radps": np.gradient(yaw, t) + noise(1e-3),
        "acc_x_mps2": noise(0.03), "acc_y_mps2": noise(0.03), "acc_z_mps2": -plant["g"] + noise(0.03),
        **{f"cmd{i + 1}": np.round(c * RAW_COMMAND_FULL_SCALE) for i, c in enumerate(cmd)},
        **{f"rpm{i + 1}": r for i, r in enumerate(rpm)},
        **{f"thrust{i + 1}_N": f for i, f in enumerate(thrust)},
        **{f"esc{i + 1}_voltage_V": np.full(n, 16.0) for i in range(4)},
        **{f"esc{i + 1}_current_A": 24.0 * np.minimum(np.abs(r) / 3533.0, 1.0) ** 3 for i, r in enumerate(rpm)},
        **{f"esc{i + 1}_temperature_K": np.full(n, 293.15) for i in range(4)},
        **{f"esc{i + 1}_error_count": np.zeros(n) for i in range(4)},
        **{name: np.zeros(n) for name in ("F_ext_x_N", "F_ext_y_N", "F_ext_z_N", "M_ext_x_Nm", "M_ext_y_Nm",
                                          "M_ext_z_Nm")},
        "supply_voltage_V": np.full(n, 16.0),
        "gripper_pos": gripper_pos, "payload_attached": attached, "payload_kg": 0.2 * attached,
        "object_x_m": obj_x, "object_y_m": obj_y, "object_z_m": obj_z,
        "contact": contact, "saturation": saturation, "controller_mode": np.ones(n),
    }
    return Telemetry({name: columns[name] for name in COLUMNS}, "<synthetic>")


#: Bounds of the synthetic scenario: (name, metric, params, comparator, limit, unit).
SYNTHETIC_BOUNDS = (
    ("depth tracking", "rmse_depth_m", {}, "le", 0.15, "m"),
    ("pitch tracking", "rmse_pitch_rad", {}, "le", 0.05, "rad"),
    ("depth overshoot", "max_overshoot_pct", {}, "le", 25.0, "%"),
    ("grasp tries", "grasp_tries", {}, "le", 1.0, "1"),
    ("release near target", "release_distance_m",
     {"target_x_m": _TARGET_XY[0], "target_y_m": _TARGET_XY[1]}, "le", 0.3, "m"),
    ("gentle touchdown", "floor_impact_speed_mps", {}, "le", 0.5, "m/s"),
)

_COMPARE = {"le": lambda v, lim: v <= lim, "ge": lambda v, lim: v >= lim}


def write_synthetic_run(run_dir: str | Path, telemetry: Telemetry, *, error: str | None = None) -> Path:
    """Write ``telemetry.csv`` and a ``summary.json`` (bounds evaluated on ``telemetry``) into ``run_dir``.

    ``error`` makes it an aborted run (verdict "error", no bounds evaluated).
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    telemetry.save(run_dir / "telemetry.csv")
    bounds = []
    for name, metric_name, params, comparator, limit, unit in ([] if error else SYNTHETIC_BOUNDS):
        value = evaluate(telemetry, metric_name, **params)
        bounds.append({"name": name, "metric": metric_name, "params": params, "value": json_safe(value), "limit": limit,
                       "comparator": comparator, "unit": unit, "passed": bool(_COMPARE[comparator](value, limit))})
    verdict = "error" if error else ("pass" if all(b["passed"] for b in bounds) else "fail")
    sim = float(telemetry.time_s[-1]) if len(telemetry) else 0.0
    summary = {
        "scenario": "synthetic", "scenario_file": "scenarios/synthetic.toml", "verdict": verdict, "error": error,
        "bounds": bounds, "metrics": summary_metrics(telemetry),
        "grasp_tries": json_safe(evaluate(telemetry, "grasp_tries")),
        "sim_time_s": sim, "wall_time_s": sim / 50.0, "real_time_factor": 50.0, "seed": 0,
        "versions": {"bench": "synthetic", "fmu": "none", "controller": "none"},
        "stages": [{"stage": s.stage, "start_s": s.start_s, "end_s": s.end_s} for s in telemetry.stages()],
        "events": [{"time_s": e.time_s, "kind": e.kind, "detail": e.detail} for e in telemetry.events()],
        "target": {"x_m": _TARGET_XY[0], "y_m": _TARGET_XY[1], "radius_m": 0.3},
        "files": {"telemetry": "telemetry.csv"},
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False), encoding="utf-8")
    return run_dir
