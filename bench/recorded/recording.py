"""What an open-loop replay needs of a recorded run, as plain arrays: the inputs and the sensed signals.

Built from a :class:`bench.telemetry.Telemetry` with telemetry.csv's column names on the AHRS
sample times (a CAN log read by :func:`bench.recorded.read_log`, or a run's own telemetry.csv): it uses
only what the robot's bus carries, never the plant's true state.

- **Inputs.** The rotor speeds of the four thrusters over each sample interval: the ESCs' own
  esc.Status rpm (``rpm1``-``rpm4``) when the log has them, else the controller's esc.RawCommand
  (``cmd1``-``cmd4``) through the bench's ESC model (:class:`bench.devices.esc.EscModel`: the T200
  curve, dead time, lag and command timeout; with ``[pool.power]``'s supply when the scenario has it).
- **The held object.** From the grasp to the release found in the log: the gripper's hardpoint.Status
  reporting a payload weight (``payload_attached``), else the closing of the gripper (``gripper_pos``)
  that the take-off (stage 3) follows, to its opening.
- **The sensed signals** (:data:`SIGNALS`): the depth sensor's depth and the AHRS's attitude and rates.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..devices.esc import EscModel
from ..errors import BadInput
from ..telemetry import Telemetry

#: The signals a replay predicts, each named as in replay.json, and the recorded column it is compared with.
SENSED: Mapping[str, str] = {
    "depth_m": "sensor_depth_m", "roll_rad": "ahrs_roll_rad", "pitch_rad": "ahrs_pitch_rad",
    "yaw_rad": "ahrs_yaw_rad", "p_radps": "gyro_p_radps", "q_radps": "gyro_q_radps", "r_radps": "gyro_r_radps",
}
SIGNALS: tuple[str, ...] = tuple(SENSED)
RPM = tuple(f"rpm{i}" for i in range(1, 5))
CMD = tuple(f"cmd{i}" for i in range(1, 5))
#: A sample interval longer than this many median intervals is a gap in the log: no segment crosses it.
GAP_FACTOR = 5.0


class RecordingError(BadInput, ValueError):
    """A recorded run the replay cannot use (names the log and what is missing)."""


@dataclass(frozen=True)
class Recording:
    """The replay's view of one log (picklable: plain arrays and strings)."""

    source: str
    time_s: np.ndarray          # (n,) the AHRS sample times (s)
    rpm: np.ndarray             # (n, 4) rotor speeds over [t_k, t_k+1] (rpm), thrusters 1-4
    sensed: np.ndarray          # (n, 7) the recorded signals, in SIGNALS order
    held_s: tuple[float, float] | None    # (grasp, release) times (s); release inf if never let go
    rotor_source: str           # "esc.Status" or "esc.RawCommand through the ESC model"
    gaps: tuple[int, ...] = ()  # indices k where t[k+1] - t[k] is a gap

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0]) if len(self) else 0.0

    def held(self, t: float) -> bool:
        """The object is in the gripper at ``t`` (s)."""
        return self.held_s is not None and self.held_s[0] <= t + 1e-9 < self.held_s[1]


def _finite(tel: Telemetry, names) -> bool:
    return all(name in tel and np.isfinite(tel[name]).any() for name in names)


def rotor_speeds(tel: Telemetry, esc: Mapping[str, float], supply=None) -> tuple[np.ndarray, str]:
    """(rpm (n, 4), what they came from): esc.Status rpm if the log has them, else the RawCommands
    through the ESC model (``supply``: a ``(spec, esc_values)`` of ``[pool.power]``, or None)."""
    if _finite(tel, RPM):
        return np.column_stack([tel[name] for name in RPM]), "esc.Status"
    if not _finite(tel, CMD):
        raise RecordingError(f"{tel.source}: neither esc.Status rpm ({', '.join(RPM)}) nor esc.RawCommand "
                             f"({', '.join(CMD)}) in the log: nothing to drive the thrusters with")
    from ..pool.power import Supply

    escs = [EscModel(i, esc) for i in range(4)]
    power = Supply(supply[0], supply[1], escs) if supply is not None else None
    t = tel.time_s
    cmd = np.column_stack([tel[name] for name in CMD])
    out = np.zeros((len(t), 4))
    for k in range(len(t)):
        h = t[k + 1] - t[k] if k + 1 < len(t) else t[k] - t[k - 1]
        if power is not None:
            power.apply(t[k], h)
        out[k] = [e.step(t[k], h) for e in escs]     # over [t_k, t_k+1]: the commands received before t_k
        row = cmd[k]
        if np.isfinite(row).all():
            for e, raw in zip(escs, row):
                e.command(int(raw), t[k])
    return out, "esc.RawCommand through the ESC model"


def held_interval(tel: Telemetry) -> tuple[float, float] | None:
    """(grasp, release) times (s) found in the log, or None when nothing was held."""
    t = tel.time_s
    if "payload_attached" in tel and np.nanmax(np.r_[tel["payload_attached"], 0.0]) > 0.5:
        flag = np.nan_to_num(tel["payload_attached"]) > 0.5
    elif "gripper_pos" in tel and "stage" in tel:
        closed = np.nan_to_num(tel["gripper_pos"]) >= 0.999
        take_off = np.flatnonzero(np.nan_to_num(tel["stage"]) >= 3)
        if not take_off.size or not closed[take_off[0]]:
            return None
        # the closed run of the gripper that holds at the take-off
        start = take_off[0]
        while start > 0 and closed[start - 1]:
            start -= 1
        flag = np.zeros(len(t), bool)
        end = take_off[0]
        while end < len(t) and closed[end]:
            end += 1
        flag[start:end] = True
    else:
        return None
    rise = np.flatnonzero(flag)
    if not rise.size:
        return None
    k0 = rise[0]
    falls = np.flatnonzero(~flag[k0:])
    return float(t[k0]), float(t[k0 + falls[0]]) if falls.size else float("inf")


def from_telemetry(tel: Telemetry, esc: Mapping[str, float], supply=None) -> Recording:
    """The :class:`Recording` of a log's telemetry, from its first sample on which every signal and rotor
    speed is known (RecordingError naming what the log lacks)."""
    missing = [column for column in SENSED.values() if column not in tel or not np.isfinite(tel[column]).any()]
    if missing:
        raise RecordingError(f"{tel.source}: the log has no {', '.join(missing)} (expected the AHRS's "
                             "ahrs.Solution and the depth sensor's StaticPressure)")
    if len(tel) < 3:
        raise RecordingError(f"{tel.source}: {len(tel)} AHRS samples; a replay needs a few seconds of log")
    rpm, rotor_source = rotor_speeds(tel, esc, supply)
    sensed = np.column_stack([tel[column] for column in SENSED.values()])
    ok = np.isfinite(sensed).all(axis=1) & np.isfinite(rpm).all(axis=1)
    first = int(np.argmax(ok))
    if not ok.any() or len(tel) - first < 3:
        raise RecordingError(f"{tel.source}: no stretch of the log where the AHRS, the depth sensor and the four "
                             "rotor speeds are all known")
    t = np.asarray(tel.time_s[first:], dtype=float)
    rpm, sensed = np.nan_to_num(rpm[first:]), sensed[first:]
    sensed = np.where(np.isfinite(sensed), sensed, np.nan)
    dt = np.diff(t)
    if (dt <= 0).any():
        raise RecordingError(f"{tel.source}: AHRS sample times do not increase (at t = {t[1:][dt <= 0][0]:.3f} s)")
    gaps = tuple(int(k) for k in np.flatnonzero(dt > GAP_FACTOR * np.median(dt)))
    return Recording(str(tel.source), t, rpm, sensed, held_interval(tel), rotor_source, gaps)


def load_telemetry(path: str | Path, nodes: str | Path | None = None) -> Telemetry:
    """The telemetry of a log: a telemetry.csv (a bench run's, or a run folder holding one) as it is, any
    other file as a CAN log through :func:`bench.recorded.read_log` (``nodes``: the role-to-id map)."""
    path = Path(path)
    if path.is_dir():
        path = path / "telemetry.csv"
    if not path.exists():
        raise RecordingError(f"{path}: no such log file")
    if path.suffix == ".csv" and path.read_text(encoding="utf-8", errors="replace")[:16].startswith("time_s,"):
        return Telemetry.load(path)
    try:
        from . import read_log
    except ImportError:
        raise RecordingError(f"{path}: reading CAN logs needs bench.recorded.read_log (not in this bench); "
                             "give a run's telemetry.csv") from None
    kwargs = {}
    if nodes is not None:
        from .nodes import NodeMap
        kwargs["nodes"] = NodeMap.load(nodes)
    return read_log(path, **kwargs).telemetry
