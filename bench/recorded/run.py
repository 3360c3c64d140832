"""A recorded run: what a CAN log of the bus says of a run, as the bench's telemetry columns.

:class:`RecordedRun` is what :func:`bench.recorded.log.read_log` returns and what judging, replaying
and comparing a log build on: the log's sensor, setpoint, command and status messages as a
:class:`~bench.telemetry.Telemetry` on the AHRS sample times (the columns of telemetry.csv a log
can give, :data:`LOG_COLUMNS`), each message kind as its own time series (:class:`Series`), the stages
found (:mod:`bench.recorded.stages`) and the counters of the reading (:class:`ReadStats`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..telemetry.columns import NAMES
from ..telemetry import StageInterval, Telemetry
from .nodes import NodeMap

#: The columns of telemetry.csv that a log of the bus gives (in schema order); the others (the plant's true
#: state, the pool's forces, the object) are not in a recorded run, so a metric asking for them fails.
LOG_COLUMNS: tuple[str, ...] = tuple(name for name in NAMES if name in {
    "time_s", "stage", "try", "ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad", "gripper_cmd",
    "sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_p_radps", "gyro_q_radps",
    "gyro_r_radps", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2", "cmd1", "cmd2", "cmd3", "cmd4",
    "rpm1", "rpm2", "rpm3", "rpm4", *(f"esc{i}_{what}" for i in range(1, 5)
                                      for what in ("voltage_V", "current_A", "temperature_K", "error_count")),
    "gripper_pos", "payload_attached", "saturation", "controller_mode"})


@dataclass(frozen=True)
class Series:
    """One message kind of the log: ``time_s`` (s, on the run's time base, increasing) and one array per field."""

    time_s: np.ndarray
    fields: Mapping[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.time_s)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]


@dataclass(frozen=True)
class Gap:
    """A stretch without AHRS samples longer than three sample periods: from ``start_s`` for ``length_s`` (s)."""

    start_s: float
    length_s: float


@dataclass(frozen=True)
class ReadStats:
    """Counters of reading a log.

    ``frames``: CAN frames read; ``fd_frames``: of them CAN FD; ``transfers``: complete transfers used or
    not, by type name and source node id; ``lost``: frames or transfers the reassembler dropped, by kind
    (``missing_frame``, ``crc``, ``truncated``, ``toggle``, ``decode``: lost frames and damage);
    ``ignored``: transfers of other traffic (a node that plays no role, a type the run does not use, a type
    the bench does not know), by type name; ``dropped_samples``: AHRS samples whose time did not advance;
    ``gaps``: where AHRS samples are missing; ``time_base``: how message times were found, by kind.
    """

    frames: int
    fd_frames: int
    transfers: Mapping[str, Mapping[int, int]]
    lost: Mapping[str, int]
    ignored: Mapping[str, int]
    dropped_samples: int
    gaps: tuple[Gap, ...]
    time_base: Mapping[str, str]

    @property
    def lost_frames(self) -> int:
        """Every frame or transfer lost or damaged (the sum of :attr:`lost`)."""
        return int(sum(self.lost.values()))

    @property
    def ignored_transfers(self) -> int:
        return int(sum(self.ignored.values()))

    def as_dict(self) -> dict:
        """JSON-ready (summary.json's ``counters.log``)."""
        return {"frames": self.frames, "fd_frames": self.fd_frames,
                "transfers": {name: {str(node): n for node, n in by_node.items()}
                              for name, by_node in self.transfers.items()},
                "lost": dict(self.lost), "lost_frames": self.lost_frames,
                "ignored": dict(self.ignored), "ignored_transfers": self.ignored_transfers,
                "dropped_samples": self.dropped_samples,
                "gaps": [{"start_s": g.start_s, "length_s": g.length_s} for g in self.gaps],
                "time_base": dict(self.time_base)}


@dataclass(frozen=True)
class RecordedRun:
    """A CAN log read as a run (see the module docstring).

    ``source``: the log file; ``telemetry``: the :data:`LOG_COLUMNS` at the AHRS sample times (``time_s``
    from 0 at the first sample), each the latest message at or before the sample (nan before the first one;
    the references interpolated between setpoints: :mod:`bench.recorded.hold`), ``stage`` and ``try`` as
    found in the log; ``series``: each message kind
    (``ahrs``, ``depth``, ``setpoint``, ``command``, ``controller_status``, ``gripper``, ``esc1``..``esc4``)
    on its own times; ``stages``: the stage intervals found; ``events``: grasp tries, grasp, release
    (``bench.telemetry.Event``-like dicts with time_s, kind, detail); ``nodes``: the roles' node ids;
    ``stats``: the counters of the reading.
    """

    source: Path
    telemetry: Telemetry
    series: Mapping[str, Series]
    stages: tuple[StageInterval, ...]
    events: tuple[dict, ...]
    nodes: NodeMap
    stats: ReadStats
    plant: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "series", MappingProxyType(dict(self.series)))

    @property
    def duration_s(self) -> float:
        """From the first to the last AHRS sample (s)."""
        t = self.telemetry.time_s
        return float(t[-1] - t[0]) if len(t) else 0.0

    @property
    def tries(self) -> int:
        """Grasp tries found (gripper close requests before the grasp, or all of them without one)."""
        return int(np.nanmax(self.telemetry["try"])) if len(self.telemetry) else 0
