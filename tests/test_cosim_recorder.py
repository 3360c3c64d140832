"""telemetry.csv: every row written reaches the file, in order, formatted by COLUMNS, whenever it is formatted."""
from __future__ import annotations

from pathlib import Path

from bench.cosim.recorder import COLUMNS, NAMES, TelemetryRecorder


def _row(k: int) -> list[float]:
    return [k * 0.01 + 1e-4 * i if fmt != "%d" else k + i for i, (_, fmt) in enumerate(COLUMNS)]


def test_rows_reach_the_file_in_order_however_they_are_formatted(tmp_path: Path):
    path = tmp_path / "telemetry.csv"
    with TelemetryRecorder(path, block_rows=7) as rec:
        for k in range(30):
            rec.write(_row(k))
            if k % 3 == 0:
                rec.catch_up()                         # what the master does while the controller computes
        assert rec.rows_written == 28                  # four whole blocks are on disk already
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(NAMES)
    fmt = ",".join(f for _, f in COLUMNS)
    assert lines[1:] == [fmt % tuple(_row(k)) for k in range(30)]


def test_a_row_is_copied_when_written(tmp_path: Path):
    path = tmp_path / "telemetry.csv"
    row = _row(1)
    with TelemetryRecorder(path) as rec:
        rec.write(row)
        row[0] = 99.0                                  # the caller reuses its list: the file keeps what was written
    assert path.read_text().splitlines()[1].startswith("0.010,")
