"""telemetry.csv: one row per communication step, flushed in blocks so a crash loses little.

The columns, their formats and sources are the one schema of
:data:`bench.telemetry.columns.SCHEMA`; :class:`RowBuilder` makes a row from the
state of a step by column name (FMU outputs by their variable names).
"""
from __future__ import annotations

import operator
from pathlib import Path
from typing import Any, Callable, NamedTuple, Sequence

from ..fmu.variables import INDEX as FMU_INDEX
from ..telemetry.columns import SCHEMA, Column

#: Column names and printf formats of telemetry.csv, in order (from the schema).
COLUMNS: tuple[tuple[str, str], ...] = tuple((c.name, c.fmt) for c in SCHEMA)
NAMES = tuple(name for name, _ in COLUMNS)
INDEX = {name: i for i, name in enumerate(NAMES)}


class StepState(NamedTuple):
    """What a telemetry row is made of: the step at ``t`` (s) and y(t), the FMU outputs."""

    t: float
    stage: int
    try_number: int
    sp: Any                 # the pilot's setpoint (bench.pilot.Setpoint)
    y: Sequence[float]
    restbus: Any            # bench.cosim.restbus.Restbus, after the step
    obj: Any                # bench.pool.object.GraspObject, after the step
    pool: Any = None        # bench.pool.Environment: what the pool applied over the step


AHRS_COLUMNS = ("ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_p_radps", "gyro_q_radps", "gyro_r_radps",
                "acc_x_mps2", "acc_y_mps2", "acc_z_mps2")

POOL_COLUMNS = ("F_ext_x_N", "F_ext_y_N", "F_ext_z_N", "M_ext_x_Nm", "M_ext_y_Nm", "M_ext_z_Nm", "supply_voltage_V")

ESC_COLUMNS = tuple(f"esc{i}_{what}" for i in range(1, 5)
                    for what in ("voltage_V", "current_A", "temperature_K", "error_count"))

#: The getters of the columns whose source is not an FMU output: by column name, or by a run of
#: consecutive column names that one getter reads at once (a sequence of values in that order).
GETTERS: dict[str | tuple[str, ...], Callable[[StepState], Any]] = {
    "time_s": lambda s: s.t,
    "stage": lambda s: s.stage,
    "try": lambda s: s.try_number,
    ("ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad"):
        lambda s: (s.sp.depth_m, s.sp.roll_rad, s.sp.pitch_rad, s.sp.yaw_rad),
    "gripper_cmd": lambda s: int(s.sp.gripper_close),
    "sensor_depth_m": lambda s: s.restbus.sensor_depth_m,
    AHRS_COLUMNS: lambda s: s.restbus.ahrs.readout,
    ("cmd1", "cmd2", "cmd3", "cmd4"): lambda s: s.restbus.controller.raw_command,
    ("rpm1", "rpm2", "rpm3", "rpm4"): lambda s: s.restbus.rpm,
    ESC_COLUMNS: lambda s: s.restbus.esc_telemetry,
    "gripper_pos": lambda s: s.restbus.gripper.position,
    "payload_attached": lambda s: int(s.obj.held),
    "payload_kg": lambda s: s.obj.spec.mass_kg if s.obj.held else 0.0,
    ("object_x_m", "object_y_m", "object_z_m"): lambda s: s.obj.position,
    "contact": lambda s: int(s.y[FMU_INDEX["contact"]] > 0.5),
    POOL_COLUMNS: lambda s: s.pool.telemetry,
    "saturation": lambda s: s.restbus.controller.saturation,
    "controller_mode": lambda s: s.restbus.controller.mode,
}


def column_names(key: str | tuple[str, ...]) -> tuple[str, ...]:
    return (key,) if isinstance(key, str) else key


class RowBuilder:
    """``build(state)``: the telemetry row of a step, in schema order, each column read by name.

    The schema is compiled once into segments: a run of FMU columns is one ``itemgetter``
    over y by the FMU variable names, a getter of :data:`GETTERS` gives one value or a run
    of values (checked to be consecutive columns of the schema here).
    """

    def __init__(self, schema: Sequence[Column] = SCHEMA):
        by_first = {column_names(key)[0]: key for key in GETTERS}
        self._segments: list[tuple[Callable[[StepState], Any], bool]] = []
        names = [c.name for c in schema]
        i = 0
        while i < len(schema):
            if schema[i].source.startswith("fmu:"):
                j = i
                while j < len(schema) and schema[j].source.startswith("fmu:"):
                    j += 1
                pick = operator.itemgetter(*(FMU_INDEX[c.source[len("fmu:"):]] for c in schema[i:j]))
                self._segments.append(((lambda s, pick=pick: pick(s.y)), True) if j - i > 1
                                      else ((lambda s, pick=pick: pick(s.y)), False))
                i = j
                continue
            key = by_first[names[i]]
            run = column_names(key)
            if tuple(names[i:i + len(run)]) != run:
                raise ValueError(f"telemetry schema: columns {run} must follow each other")
            self._segments.append((GETTERS[key], not isinstance(key, str)))
            i += len(run)

    def build(self, state: StepState) -> list:
        row: list = []
        for get, many in self._segments:
            if many:
                row.extend(get(state))
            else:
                row.append(get(state))
        return row


class TelemetryRecorder:
    """``with TelemetryRecorder(path) as rec: rec.write(row)``; rows are sequences in COLUMNS order.

    ``write`` only keeps the row; it is formatted by :meth:`catch_up` (the master
    calls it while the controller works on a sample, off the lockstep's critical
    path) or at the latest when a block of ``block_rows`` is written to the file.
    """

    def __init__(self, path: Path, block_rows: int = 100):
        self.path = Path(path)
        self.block_rows = block_rows
        self._format = ",".join(fmt for _, fmt in COLUMNS)
        self._rows: list[str] = []
        self._pending: list[tuple] = []
        self._file = open(self.path, "w", encoding="ascii", newline="\n")
        self._file.write(",".join(NAMES) + "\n")
        self._file.flush()
        self.rows_written = 0

    def write(self, row: Sequence[float]) -> None:
        self._pending.append(tuple(row))
        if len(self._rows) + len(self._pending) >= self.block_rows:
            self.flush()

    def catch_up(self) -> None:
        """Format the rows written since the last call."""
        if self._pending:
            fmt = self._format
            self._rows.extend(fmt % row for row in self._pending)
            self._pending.clear()

    def flush(self) -> None:
        self.catch_up()
        if self._rows and self._file is not None:
            self._file.write("\n".join(self._rows) + "\n")
            self._file.flush()
            self.rows_written += len(self._rows)
            self._rows.clear()

    def close(self) -> None:
        if self._file is not None:
            self.flush()
            self._file.close()
            self._file = None

    def __enter__(self) -> "TelemetryRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
