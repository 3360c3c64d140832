"""Recorded telemetry of one run: ``telemetry.csv`` as NumPy columns.

The co-simulation master writes one row per communication step (10 ms of
simulated time) with the columns of :data:`COLUMNS`.  :class:`Telemetry` loads
them into float64 arrays, gives attribute and item access (``t.depth_m``,
``t["try"]``) and derives what the recording implies: the intervals of the
procedure's stages (Section 5.1) and the events (stage changes, grasp tries,
grasp, release, floor contact).
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Iterator, Mapping

import numpy as np

from ..errors import BadInput
from ..events import Event
from .columns import NAMES

#: Column names of ``telemetry.csv``, in the order the master writes them: the names of the
#: one schema (:data:`bench.telemetry.columns.SCHEMA`, with units, formats and sources).
COLUMNS: tuple[str, ...] = NAMES

#: The stages of the procedure (Section 5.1): 1 descend, 2 grasp, 3 take off, 4 carry and release.
PROCEDURE: tuple[int, ...] = (1, 2, 3, 4)


class TelemetryError(BadInput, ValueError):
    """Telemetry that cannot be read or used (names the file, line or column)."""


class MissingColumn(TelemetryError, KeyError, AttributeError):
    """A column the caller needs is not in the recording (item or attribute access)."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class StageInterval:
    """One stage of the procedure: recorded from ``start_s`` to ``end_s`` (s, simulated time)."""

    stage: int
    start_s: float
    end_s: float

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s


class Telemetry:
    """Columns of a recording, each a 1-D float64 array of the same length.

    Build one with :meth:`load` (a ``telemetry.csv``) or :meth:`from_arrays`.
    Only ``time_s`` is required; the metrics name the columns they need and a
    missing one raises :class:`TelemetryError`.
    """

    def __init__(self, columns: Mapping[str, np.ndarray], source: str = "<arrays>", truncated: bool = False):
        if "time_s" not in columns:
            raise TelemetryError(f"{source}: no time_s column (columns: {', '.join(columns) or 'none'})")
        arrays = {}
        n = None
        for name, values in columns.items():
            a = np.asarray(values, dtype=float)
            if a.ndim != 1:
                raise TelemetryError(f"{source}: column {name!r} must be 1-D, has shape {a.shape}")
            if n is not None and len(a) != n:
                raise TelemetryError(f"{source}: column {name!r} has {len(a)} rows, expected {n}")
            n = len(a)
            a.flags.writeable = False
            arrays[name] = a
        if n and np.any(np.diff(arrays["time_s"]) <= 0):
            k = int(np.argmax(np.diff(arrays["time_s"]) <= 0)) + 1
            raise TelemetryError(f"{source}: time_s must increase, row {k + 1} has {arrays['time_s'][k]} s")
        self._columns = MappingProxyType(arrays)
        self.source = source
        #: True when the file ended in a partial row (a run that aborted mid-write), which was dropped.
        self.truncated = truncated

    # ------------------------------------------------------------ construction
    @classmethod
    def from_arrays(cls, **columns: np.ndarray) -> "Telemetry":
        """Telemetry from keyword arrays, e.g. ``Telemetry.from_arrays(time_s=t, depth_m=z)``.

        ``try`` is a Python keyword: pass it as ``**{"try": tries}``.
        """
        return cls(columns)

    @classmethod
    def load(cls, path: str | Path) -> "Telemetry":
        """Read a ``telemetry.csv`` (header row, then one numeric row per step)."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise TelemetryError(f"{path}: cannot read telemetry: {exc}") from exc
        lines = text.splitlines()
        if not lines or not lines[0].strip():
            raise TelemetryError(f"{path}: empty file, expected a header row ({', '.join(COLUMNS[:3])}, ...)")
        header = [h.strip() for h in next(csv.reader(io.StringIO(lines[0])))]
        if len(set(header)) != len(header):
            dup = sorted({h for h in header if header.count(h) > 1})
            raise TelemetryError(f"{path}: duplicate column names in the header: {', '.join(dup)}")
        rows = [line for line in lines[1:] if line.strip()]
        truncated = bool(rows) and not text.endswith("\n") and rows[-1].count(",") != len(header) - 1
        if truncated:
            rows.pop()
        if not rows:
            return cls({h: np.empty(0) for h in header}, str(path))
        try:
            data = np.loadtxt(rows, delimiter=",", dtype=float, ndmin=2)
        except ValueError as exc:
            # numpy counts data rows from 1; the file has the header on line 1.
            raise TelemetryError(f"{path}: expected {len(header)} numbers per row after the header: {exc}") from exc
        if data.shape[1] != len(header):
            raise TelemetryError(f"{path}: rows have {data.shape[1]} values, the header names {len(header)}")
        return cls({h: data[:, i] for i, h in enumerate(header)}, str(path), truncated)

    def save(self, path: str | Path) -> Path:
        """Write the columns as a ``telemetry.csv`` (the format :meth:`load` reads)."""
        path = Path(path)
        names = list(self._columns)
        data = np.column_stack([self._columns[n] for n in names]) if len(self) else np.empty((0, len(names)))
        np.savetxt(path, data, fmt="%.10g", delimiter=",", header=",".join(names), comments="")
        return path

    # ------------------------------------------------------------ access
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._columns)

    def __len__(self) -> int:
        return len(self._columns["time_s"])

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise MissingColumn(f"{self.source}: no column {name!r} (columns: {', '.join(self._columns)})") from None

    def __getattr__(self, name: str) -> np.ndarray:
        columns = self.__dict__.get("_columns")
        if columns is None or name.startswith("__"):
            raise AttributeError(name)
        return self[name]

    def __repr__(self) -> str:
        span = f"{self.time_s[0]:.2f}..{self.time_s[-1]:.2f} s" if len(self) else "empty"
        return f"<Telemetry {self.source}: {len(self)} rows x {len(self._columns)} columns, {span}>"

    @property
    def dt_s(self) -> float:
        """Median sample spacing (s); nan with fewer than two rows."""
        return float(np.median(np.diff(self.time_s))) if len(self) > 1 else float("nan")

    def has(self, *names: str) -> bool:
        """True when every named column is present."""
        return all(n in self._columns for n in names)

    # ------------------------------------------------------------ derived
    def stages(self) -> list[StageInterval]:
        """Contiguous runs of a nonzero ``stage``, in order.

        A run lasts from its first sample to the first sample of the next run
        (or the last sample of the recording), so consecutive stages touch.
        """
        if len(self) == 0:
            return []
        stage = self["stage"].astype(int)
        t = self.time_s
        starts = np.flatnonzero(np.r_[True, stage[1:] != stage[:-1]])
        ends = np.r_[starts[1:], len(t) - 1]
        return [
            StageInterval(int(stage[s]), float(t[s]), float(t[e]))
            for s, e in zip(starts, ends)
            if stage[s] != 0
        ]

    def stage_mask(self, stages: tuple[int, ...] = PROCEDURE) -> np.ndarray:
        """Boolean mask of the samples recorded in one of ``stages``."""
        return np.isin(self["stage"].astype(int), stages)

    def edges(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Indices where a 0/1 column goes 0 -> 1 (rising) and 1 -> 0 (falling).

        The index is that of the first sample with the new value.
        """
        flag = self[name] > 0.5
        change = np.flatnonzero(flag[1:] != flag[:-1]) + 1
        return change[flag[change]], change[~flag[change]]

    def events(self) -> list[Event]:
        """Events derivable from the recording, sorted by time.

        stage: ``stage`` changes; try: ``try`` increases; grasp / release:
        ``payload_attached`` 0 -> 1 / 1 -> 0; contact: ``contact`` 0 -> 1.
        Columns that are absent contribute nothing.
        """
        if len(self) == 0:
            return []
        t = self.time_s
        events: list[Event] = []
        if "stage" in self:
            stage = self["stage"].astype(int)
            for k in np.flatnonzero(stage[1:] != stage[:-1]) + 1:
                events.append(Event(float(t[k]), "stage", f"stage {stage[k - 1]} -> {stage[k]}"))
        if "try" in self:
            tries = self["try"].astype(int)
            for k in np.flatnonzero(tries[1:] > tries[:-1]) + 1:
                events.append(Event(float(t[k]), "try", f"grasp try {tries[k]}"))
        if "payload_attached" in self:
            rise, fall = self.edges("payload_attached")
            kg = self["payload_kg"] if "payload_kg" in self else None
            for k in rise:
                detail = f"payload attached ({kg[k]:.3f} kg)" if kg is not None else "payload attached"
                events.append(Event(float(t[k]), "grasp", detail))
            for k in fall:
                events.append(Event(float(t[k]), "release", "payload released"))
        if "contact" in self:
            for k in self.edges("contact")[0]:
                events.append(Event(float(t[k]), "contact", "floor contact"))
        order = {"stage": 0, "try": 1, "grasp": 2, "release": 3, "contact": 4}
        return sorted(events, key=lambda e: (e.time_s, order[e.kind]))
