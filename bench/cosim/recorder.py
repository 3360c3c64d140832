"""telemetry.csv: one row per communication step, flushed in blocks so a crash loses little."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

#: Column names and printf formats of telemetry.csv (the contract bench/report reads).
COLUMNS: tuple[tuple[str, str], ...] = (
    ("time_s", "%.3f"), ("stage", "%d"), ("try", "%d"),
    ("ref_depth_m", "%.6g"), ("ref_roll_rad", "%.6g"), ("ref_pitch_rad", "%.6g"), ("ref_yaw_rad", "%.6g"),
    ("gripper_cmd", "%d"),
    ("x_m", "%.7g"), ("y_m", "%.7g"), ("z_m", "%.7g"),
    ("roll_rad", "%.7g"), ("pitch_rad", "%.7g"), ("yaw_rad", "%.7g"),
    ("u_mps", "%.6g"), ("v_mps", "%.6g"), ("w_mps", "%.6g"),
    ("p_radps", "%.6g"), ("q_radps", "%.6g"), ("r_radps", "%.6g"),
    ("depth_m", "%.7g"), ("sensor_depth_m", "%.7g"),
    ("ahrs_roll_rad", "%.6g"), ("ahrs_pitch_rad", "%.6g"), ("ahrs_yaw_rad", "%.6g"),
    ("gyro_p_radps", "%.6g"), ("gyro_q_radps", "%.6g"), ("gyro_r_radps", "%.6g"),
    ("acc_x_mps2", "%.6g"), ("acc_y_mps2", "%.6g"), ("acc_z_mps2", "%.6g"),
    ("cmd1", "%d"), ("cmd2", "%d"), ("cmd3", "%d"), ("cmd4", "%d"),
    ("rpm1", "%.6g"), ("rpm2", "%.6g"), ("rpm3", "%.6g"), ("rpm4", "%.6g"),
    ("thrust1_N", "%.6g"), ("thrust2_N", "%.6g"), ("thrust3_N", "%.6g"), ("thrust4_N", "%.6g"),
    ("gripper_pos", "%.4g"), ("payload_attached", "%d"), ("payload_kg", "%.6g"),
    ("object_x_m", "%.6g"), ("object_y_m", "%.6g"), ("object_z_m", "%.6g"),
    ("contact", "%d"), ("saturation", "%d"), ("controller_mode", "%d"),
)
NAMES = tuple(name for name, _ in COLUMNS)
INDEX = {name: i for i, name in enumerate(NAMES)}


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
