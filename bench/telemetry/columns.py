"""The one telemetry schema: every column of telemetry.csv with its unit, printf format and source.

The recorder (:mod:`bench.cosim.recorder`) writes these columns in this order with
these formats; the table (:mod:`bench.telemetry.table`), the metrics and the report
read them by name.  ``source`` says where a value comes from: ``fmu:<name>`` is the
plant FMU's output ``<name>`` at t_k (:data:`bench.fmu.variables.OUTPUTS`), used
as it is; any other source is something the bench records (its getter is
:data:`bench.cosim.recorder.GETTERS`, by column name).
"""
from __future__ import annotations

from typing import NamedTuple


class Column(NamedTuple):
    name: str
    unit: str          # SI, "1" for a number, "" for codes and flags
    fmt: str           # printf format in telemetry.csv
    source: str


def _fmu(name: str, unit: str, fmt: str, variable: str) -> Column:
    return Column(name, unit, fmt, f"fmu:{variable}")


#: telemetry.csv, one row per communication step, in column order.
SCHEMA: tuple[Column, ...] = (
    Column("time_s", "s", "%.3f", "t_k = k h"),
    Column("stage", "", "%d", "pilot: stage 0..4 (0 = pre-roll) of the procedure (Section 5.1)"),
    Column("try", "", "%d", "pilot: grasp try number"),
    Column("ref_depth_m", "m", "%.6g", "pilot setpoint"),
    Column("ref_roll_rad", "rad", "%.6g", "pilot setpoint"),
    Column("ref_pitch_rad", "rad", "%.6g", "pilot setpoint"),
    Column("ref_yaw_rad", "rad", "%.6g", "pilot setpoint"),
    Column("gripper_cmd", "", "%d", "pilot setpoint: 1 close"),
    _fmu("x_m", "m", "%.7g", "x"), _fmu("y_m", "m", "%.7g", "y"), _fmu("z_m", "m", "%.7g", "z"),
    _fmu("roll_rad", "rad", "%.7g", "phi"), _fmu("pitch_rad", "rad", "%.7g", "theta"),
    _fmu("yaw_rad", "rad", "%.7g", "psi"),
    _fmu("u_mps", "m/s", "%.6g", "u"), _fmu("v_mps", "m/s", "%.6g", "v"), _fmu("w_mps", "m/s", "%.6g", "w"),
    _fmu("p_radps", "rad/s", "%.6g", "p"), _fmu("q_radps", "rad/s", "%.6g", "q"),
    _fmu("r_radps", "rad/s", "%.6g", "r"),
    _fmu("depth_m", "m", "%.7g", "z"),
    Column("sensor_depth_m", "m", "%.7g", "depth sensor: last air_data.StaticPressure, (p - p_atm) / (rho g)"),
    Column("ahrs_roll_rad", "rad", "%.6g", "AHRS: last ahrs.Solution, as the controller decodes it"),
    Column("ahrs_pitch_rad", "rad", "%.6g", "AHRS"),
    Column("ahrs_yaw_rad", "rad", "%.6g", "AHRS"),
    Column("gyro_p_radps", "rad/s", "%.6g", "AHRS"),
    Column("gyro_q_radps", "rad/s", "%.6g", "AHRS"),
    Column("gyro_r_radps", "rad/s", "%.6g", "AHRS"),
    Column("acc_x_mps2", "m/s2", "%.6g", "AHRS: specific force"),
    Column("acc_y_mps2", "m/s2", "%.6g", "AHRS"),
    Column("acc_z_mps2", "m/s2", "%.6g", "AHRS"),
    *(Column(f"cmd{i}", "", "%d", "controller: last esc.RawCommand value (int14)") for i in range(1, 5)),
    *(Column(f"rpm{i}", "rpm", "%.6g", "rotor speed over [t_k, t_k+1] (ESC model or real ESC)") for i in range(1, 5)),
    *(column for i in range(1, 5) for column in (
        Column(f"esc{i}_voltage_V", "V", "%.4g", "ESC: last esc.Status voltage (real ESC) or the model's supply"),
        Column(f"esc{i}_current_A", "A", "%.4g", "ESC: last esc.Status current"),
        Column(f"esc{i}_temperature_K", "K", "%.5g", "ESC: last esc.Status temperature"),
        Column(f"esc{i}_error_count", "", "%d", "ESC: last esc.Status error_count"))),
    *(_fmu(f"thrust{i}_N", "N", "%.6g", f"thrust{i}") for i in range(1, 5)),
    *(Column(f"F_ext_{axis}_N", "N", "%.6g", "pool (bench.pool): the models' force in {n} at the body origin over "
             "[t_k, t_k+1], the FMU's F_ext") for axis in "xyz"),
    *(Column(f"M_ext_{axis}_Nm", "N.m", "%.6g", "pool (bench.pool): the models' moment in {b} over [t_k, t_k+1], "
             "the FMU's M_ext") for axis in "xyz"),
    Column("supply_voltage_V", "V", "%.5g", "pool.power: the supply's terminal voltage over [t_k, t_k+1] "
           "([esc].voltage without [pool.power])"),
    Column("gripper_pos", "1", "%.4g", "gripper: 0 open .. 1 closed, after the step"),
    Column("payload_attached", "", "%d", "object held: 0/1"),
    Column("payload_kg", "kg", "%.6g", "mass of the held object"),
    Column("object_x_m", "m", "%.6g", "object position"),
    Column("object_y_m", "m", "%.6g", "object position"),
    Column("object_z_m", "m", "%.6g", "object position"),
    Column("contact", "", "%d", "FMU output contact > 0.5: the skids touch the floor"),
    Column("saturation", "", "%d", "controller: last udrobot.ControllerStatus saturation code"),
    Column("controller_mode", "", "%d", "controller: last udrobot.ControllerStatus mode code"),
)

#: The column names, in order.
NAMES: tuple[str, ...] = tuple(c.name for c in SCHEMA)
#: Each column by name.
BY_NAME: dict[str, Column] = {c.name: c for c in SCHEMA}
