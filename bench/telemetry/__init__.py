"""The run's data model: telemetry.csv's one schema (:mod:`.columns`) and the recording as columns (:mod:`.table`).

The recorder (:mod:`bench.cosim.recorder`) writes the rows, the metrics (:mod:`bench.metrics`) and
the report (:mod:`bench.report`) read them; none of this needs a plotting library.
"""
from __future__ import annotations

from .columns import BY_NAME, NAMES, SCHEMA, Column
from .table import COLUMNS, PROCEDURE, Event, MissingColumn, StageInterval, Telemetry, TelemetryError

__all__ = ["BY_NAME", "COLUMNS", "Column", "Event", "MissingColumn", "NAMES", "PROCEDURE", "SCHEMA", "StageInterval",
           "Telemetry", "TelemetryError"]
