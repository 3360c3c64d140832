"""Read a CAN log of the bus as a recorded run: :func:`read_log`.

python-can's ``can.LogReader`` reads the file (candump ``.log``, ``.asc``, ``.blf``, ``.csv``, ``.trc``, ...),
the bench's DroneCAN reassembler (:class:`bench.canbus.codec.Reassembler`: the dronecan DSDL types,
classic and CAN FD frames) turns its frames into transfers, and each transfer of a role's node
(:class:`~bench.recorded.nodes.NodeMap`) of a kind the run uses (:mod:`bench.recorded.kinds`) becomes a
sample of that kind's :class:`~bench.recorded.run.Series`.  Frames lost or damaged are counted, not
fatal; so are transfers of other traffic.

Times: every message on the AHRS's clock, from its first sample (:mod:`bench.recorded.clock`): by its
own uavcan.Timestamp where it has one (ahrs.Solution, udrobot.PilotSetpoint), else by its frame's time.
"""
from __future__ import annotations

import collections
from pathlib import Path
from typing import Iterable, Mapping

import can
import numpy as np

from ..canbus import codec
from ..errors import BadInput
from ..telemetry import Telemetry
from .clock import place
from .hold import held, telemetry_columns
from .kinds import BY_TYPE_AND_ROLE, KINDS
from .nodes import NodeMap
from .run import LOG_COLUMNS, Gap, ReadStats, RecordedRun, Series
from .stages import find_stages

#: Reassembler drop kinds that mean other traffic, not lost frames.
_OTHER_TRAFFIC = ("not_dronecan", "anonymous", "unknown_type")
#: What python-can's readers raise on a line or block they cannot parse.
_READ_ERRORS = (ValueError, IndexError, KeyError, TypeError, OSError, EOFError, AttributeError)
#: Formats whose files are lines of text (a cut last line is a truncated log).
_TEXT_SUFFIXES = (".log", ".asc", ".csv", ".trc")


class LogError(BadInput, ValueError):
    """A log that cannot be judged: the message names the file and what is missing or wrong (exit status 2)."""


def read_log(path: str | Path, *, nodes: NodeMap | None = None, fd: bool | None = None,
             plant: Mapping[str, float] | None = None, carry_depths: int | None = None) -> RecordedRun:
    """The recorded run of the CAN log ``path`` (see the module docstring).

    ``nodes``: the roles' node ids (default: the bench's, :meth:`NodeMap.default`); ``fd``: the frames' kind
    (None: as the file says, and CAN FD for a frame of more than 8 bytes, which the CSV format does not
    flag; True / False: every frame CAN FD / classic); ``plant``: [plant] values (``p_atm``, ``rho``, ``g``)
    over udrobot.toml's for the depth from pressure; ``carry_depths``: how many depths the pilot holds in
    stage 3 (the scenario's ``len([pilot].carry_depths_m)``), to find where stage 4 begins
    (:func:`bench.recorded.stages.find_stages`).  Raises :class:`LogError` for a file that is missing,
    empty, truncated, of a format python-can does not read, or without AHRS samples.
    """
    path = Path(path)
    nodes = nodes or NodeMap.default()
    frames = _frames(path, fd)
    raw, stats = _transfers(frames, nodes)
    if not raw["ahrs"]:
        found = ", ".join(f"{name} x{sum(by_node.values())}" for name, by_node in stats["transfers"].items())
        raise LogError(f"{path}: no ahrs.Solution from the AHRS (node {nodes.ahrs}): the log holds no sensor "
                       f"samples to judge ({stats['frames']} frames; transfers: {found or 'none'}); "
                       "if the AHRS has another node id, say so with --nodes FILE (ahrs = ID)")
    series, time_base, dropped = _series(raw)
    gaps = _gaps(series["ahrs"].time_s)
    read = ReadStats(frames=stats["frames"], fd_frames=stats["fd_frames"],
                     transfers={k: dict(v) for k, v in stats["transfers"].items()},
                     lost=dict(stats["lost"]), ignored=dict(stats["ignored"]), dropped_samples=dropped,
                     gaps=gaps, time_base=time_base)
    plant_values = _plant(plant)
    columns = telemetry_columns(series, plant_values)
    moves = {**columns, "ref_depth_m": held(series["setpoint"], columns["time_s"], "depth_m"),   # as sent
             "armed": held(series["setpoint"], columns["time_s"], "armed")}
    stages, events, stage, tries = find_stages(moves, carry_depths)
    columns["stage"], columns["try"] = stage, tries
    telemetry = Telemetry({name: columns[name] for name in LOG_COLUMNS if name in columns}, str(path))
    return RecordedRun(path, telemetry, series, tuple(stages), tuple(events), nodes, read, plant_values)


def _plant(overrides: Mapping[str, float] | None) -> dict[str, float]:
    from ..params import load
    values = load().values("plant")
    values.update({k: float(v) for k, v in (overrides or {}).items()})
    return values


# ---------------------------------------------------------------------- frames
def _frames(path: Path, fd: bool | None) -> Iterable[can.Message]:
    if not path.is_file():
        raise LogError(f"{path}: no such file (expected a CAN log)")
    size = path.stat().st_size
    if size == 0:
        raise LogError(f"{path}: empty file (expected a CAN log: candump .log, .asc, .blf, .csv, .trc)")
    suffix = path.suffix.lower()
    if suffix in _TEXT_SUFFIXES:
        with open(path, "rb") as f:
            f.seek(size - 1)
            if f.read(1) != b"\n":
                raise LogError(f"{path}: truncated: its last line is cut (the file does not end with a line end); "
                               "remove the cut line to judge what was recorded before it")
    try:
        reader = can.LogReader(path)
    except ValueError as exc:
        raise LogError(f"{path}: {exc}; expected a format python-can reads (.log candump, .asc, .blf, .csv, "
                       ".trc, optionally .gz)") from None
    except _READ_ERRORS as exc:
        raise LogError(f"{path}: cannot be read as a CAN log: {type(exc).__name__}: {exc}") from None
    told = getattr(reader, "file_size", 0)                 # BLF: the header says how long the file is
    if isinstance(reader, can.BLFReader) and told and told != size:
        reader.stop()
        raise LogError(f"{path}: truncated: its header says {told} bytes, the file has {size} (a partial copy?)")
    return _checked(reader, path, fd)


def _checked(reader, path: Path, fd: bool | None) -> Iterable[can.Message]:
    count = 0
    with reader:
        frames = iter(reader)
        while True:
            try:
                frame = next(frames)
            except StopIteration:
                break
            except _READ_ERRORS as exc:
                raise LogError(f"{path}: truncated or damaged after {count} frames: python-can cannot read on "
                               f"({type(exc).__name__}: {exc})") from None
            count += 1
            if fd is not None:
                frame.is_fd = fd
            elif len(frame.data) > 8:
                frame.is_fd = True
            yield frame
    if count == 0:
        raise LogError(f"{path}: no CAN frames in it (an empty log, or not a CAN log of a format python-can reads)")


# ---------------------------------------------------------------------- transfers
def _transfers(frames: Iterable[can.Message], nodes: NodeMap) -> tuple[dict, dict]:
    """Per kind, the list of (frame time us, own timestamp us or None, values); and the counters."""
    reassembler = codec.Reassembler(warn=False)
    role_of = {node: role for role, node in nodes.as_dict().items()}
    raw: dict[str, list] = {k.name: [] for k in KINDS}
    transfers: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    ignored: collections.Counter = collections.Counter()
    n = fd_frames = 0
    for frame in frames:
        n += 1
        fd_frames += frame.is_fd
        transfer = reassembler.feed(frame)
        if transfer is None:
            continue
        name = transfer.type_name
        transfers[name][transfer.source_node_id] += 1
        role = role_of.get(transfer.source_node_id)
        kind = BY_TYPE_AND_ROLE.get((transfer.data_type_id, role)) if transfer.dest_node_id is None else None
        if kind is None:
            if not (role is not None and name == "uavcan.protocol.NodeStatus"):
                ignored[name] += 1
            continue
        payload = transfer.payload
        stamp = int(payload.timestamp.usec) if kind.stamped else None
        raw[kind.name].append((int(round(transfer.timestamp * 1e6)), stamp, kind.read(payload)))
    errors = reassembler.errors
    for kind in _OTHER_TRAFFIC:
        if errors.get(kind):
            ignored[f"({kind} frames)"] += errors[kind]
    lost = {kind: count for kind, count in errors.items() if kind not in _OTHER_TRAFFIC and count}
    return raw, {"frames": n, "fd_frames": int(fd_frames), "transfers": transfers, "lost": lost, "ignored": ignored}


# ---------------------------------------------------------------------- times
def _series(raw: Mapping[str, list]) -> tuple[dict[str, Series], dict[str, str], int]:
    """Each kind on the run's time base (:func:`bench.recorded.clock.place`, in s); AHRS samples whose time
    does not advance are dropped (counted)."""
    times, time_base = place(raw, {kind.name: kind.stamped for kind in KINDS})
    series: dict[str, Series] = {}
    dropped = 0
    for kind in KINDS:
        t = times[kind.name]
        values = np.array([r[2] for r in raw[kind.name]], dtype=float).reshape(len(t), len(kind.fields))
        order = np.argsort(t, kind="stable")            # a message's place on the time base, log order on ties
        t, values = t[order], values[order]
        if kind.name == "ahrs":
            keep = np.r_[True, np.diff(t) > 0]
            dropped = int(np.count_nonzero(~keep))
            t, values = t[keep], values[keep]
        series[kind.name] = Series(t / 1e6, {name: values[:, i] for i, name in enumerate(kind.fields)})
        series[kind.name].time_s.flags.writeable = False
    return series, time_base, dropped


def _gaps(t: np.ndarray) -> tuple[Gap, ...]:
    if len(t) < 3:
        return ()
    dt = np.diff(t)
    period = float(np.median(dt))
    return tuple(Gap(float(t[k]), float(dt[k])) for k in np.flatnonzero(dt > 3 * period))
