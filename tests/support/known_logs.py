"""Logs made by the bench with known values: short ball runs (bench.api) of a robot off the shipped ball.

Each log is a run's telemetry.csv cut to the columns a CAN log gives (bench/recorded's reader: the
sensors, setpoints, commands, ESC and gripper status; no true state), so that nothing the replay or
the fit uses can come from the plant's own state.
"""
from __future__ import annotations

from pathlib import Path

from bench import api
from bench.telemetry import Telemetry

#: The robot that made the logs, against the shipped ball's 0 N and 4.1e-6 N/rpm2.
TRUTH = {"pool.mass.buoyancy_N": 1.5, "plant.K_f": 4.5e-6}
DURATION_S = 90.0            # the dive, the search and the first grasp try of the ball (stage 2 at about 95 s)
SEEDS = (1, 2, 3)
LOG_COLUMNS = ("time_s", "stage", "try", "ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad",
               "gripper_cmd", "sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_p_radps",
               "gyro_q_radps", "gyro_r_radps", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2",
               *(f"cmd{i}" for i in range(1, 5)), *(f"rpm{i}" for i in range(1, 5)), "gripper_pos",
               "payload_attached")


def log_only(telemetry_csv: Path, out: Path) -> Path:
    """The run's telemetry.csv with only the columns a CAN log gives, written to ``out``."""
    full = Telemetry.load(telemetry_csv)
    Telemetry({name: full[name] for name in LOG_COLUMNS}, str(out)).save(out)
    return out


def make_logs(tmp_path_factory, fmu_path) -> dict[int, Path]:
    """seed -> a log (log-only telemetry.csv) of the ball flown by the robot of TRUTH, for SEEDS."""
    logs = {}
    for seed in SEEDS:
        out = tmp_path_factory.mktemp(f"known-seed{seed}")
        result = api.run(api.load("ball", {**TRUTH, "scenario.duration_s": DURATION_S}), out=out / "run",
                         seed=seed, report=False, fmu=fmu_path)
        assert result.verdict != "error", result.summary.get("error")
        logs[seed] = log_only(out / "run" / "telemetry.csv", out / "log.csv")
    return logs
