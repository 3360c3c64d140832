"""telemetry.csv: every row written reaches the file, in order, formatted by COLUMNS, whenever it is formatted."""
from __future__ import annotations

from pathlib import Path

from bench.cosim.recorder import COLUMNS, NAMES, TelemetryRecorder
from support.paths import ROOT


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


def test_one_schema_every_column_has_a_source_the_recorder_reads():
    from bench.cosim.recorder import GETTERS, RowBuilder, column_names
    from bench.fmu.variables import OUTPUTS
    from bench.telemetry.columns import SCHEMA
    from bench.telemetry.table import COLUMNS as REPORT_COLUMNS

    assert REPORT_COLUMNS == NAMES == tuple(c.name for c in SCHEMA)
    fmu = [c for c in SCHEMA if c.source.startswith("fmu:")]
    assert len(fmu) == 17 and all(c.source[4:] in OUTPUTS for c in fmu)
    got = [name for key in GETTERS for name in column_names(key)]
    assert sorted(got) == sorted({c.name for c in SCHEMA} - {c.name for c in fmu})   # each column read once
    RowBuilder()                                  # the runs of columns a getter reads follow each other


def test_the_metrics_read_only_columns_of_the_schema():
    import re

    from bench.telemetry.columns import BY_NAME
    metrics = ROOT / "bench" / "metrics"
    code = ["\n".join(line for line in f.read_text().splitlines() if not line.startswith(("from ", "import ")))
            for f in metrics.glob("*.py")]
    used = {m for text in code for m in re.findall(r"telemetry\.([a-z_0-9]+)\b(?!\()", text)}
    used |= {m for text in code for m in re.findall(r"telemetry\[\"([a-z_0-9]+)\"\]", text)}
    methods = {"stages", "events", "source", "truncated", "columns", "time_s"}
    assert used - methods, "the scan found no column"
    assert sorted(used - methods - set(BY_NAME)) == []
