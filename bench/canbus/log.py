"""Standard CAN logs of the bus on simulated time, and decoding them back to DroneCAN.

:class:`SimTimeLogger` is a python-can listener: put it on the bench's
:class:`~bench.canbus.node.Node` and it writes every frame of the bus, stamped
with the simulated time, through ``can.Logger`` (the suffix picks the format:
``.log`` candump, ``.asc`` Vector ASC, ``.blf`` Vector BLF, and whatever else
python-can writes).  The files read back with ``can.LogReader`` and replay
with ``python -m can.player``.  Simulated time starts at 0 s: candump keeps it
as is; python-can's ASC and BLF writers, seeing no Unix time, store times
relative to the first frame (the co-simulation logs a frame at t = 0).

:func:`decode_log` and :func:`format_transfer` turn a log into DroneCAN
messages; :func:`decode_command` is ``bench decode LOG``.
"""
from __future__ import annotations

import copy
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, TextIO

import can
from dronecan import dsdl
from dronecan.transport import ArrayValue, CompoundValue, get_fields

from bench.canbus import codec, ids
from bench.canbus.compiled import Record


#: Writers that turn a frame into bytes at once and keep no reference to it.
_FORMAT_AT_ONCE = (can.CanutilsLogWriter, can.ASCWriter, can.BLFWriter)


class SimTimeLogger(can.Listener):
    """Writes every frame it is given to ``path``, timestamped with ``clock()`` (s of simulated time),
    or with the frame's own timestamp when ``clock`` is None (the sender stamped it with simulated
    time: :class:`bench.cosim.port.BenchPort` does, as it logs after the fact).

    The frame is not changed: writers that format it at once (candump, ASC,
    BLF) see it with the simulated time for the length of the call, others get
    a stamped copy.

    Files are flushed at least every ``flush_period_s`` of wall-clock time
    (the wall clock paces the flushing only, it never reaches a timestamp),
    so a crash loses at most about that much of the log.  ``stop()`` may be
    called more than once.
    """

    def __init__(self, path: str | Path, clock: Callable[[], float] | None, *, flush_period_s: float = 1.0) -> None:
        self.path = Path(path)
        self.clock = clock
        self.flush_period_s = flush_period_s
        self.frames = 0
        self._writer = can.Logger(self.path)
        self._in_place = isinstance(self._writer, _FORMAT_AT_ONCE)
        self._stopped = False
        self._next_flush = time.monotonic() + flush_period_s

    def on_message_received(self, msg: can.Message) -> None:
        if self._stopped:
            return
        if self.clock is None:
            self._writer.on_message_received(msg)
        elif self._in_place:
            received, msg.timestamp = msg.timestamp, float(self.clock())
            try:
                self._writer.on_message_received(msg)
            finally:
                msg.timestamp = received
        else:
            stamped = copy.copy(msg)
            stamped.timestamp = float(self.clock())
            self._writer.on_message_received(stamped)
        self.frames += 1
        if time.monotonic() >= self._next_flush:
            self.flush()

    def flush(self) -> None:
        """Push what is buffered to the file (BLF: close the current container)."""
        if self._stopped:
            return
        container_flush = getattr(self._writer, "_flush", None)  # can.BLFWriter buffers whole containers
        if container_flush is not None:
            container_flush()
        file = getattr(self._writer, "file", None)
        if file is not None:
            file.flush()
        self._next_flush = time.monotonic() + self.flush_period_s

    def stop(self) -> None:
        """Flush and close the file (safe to call twice)."""
        if not self._stopped:
            self._stopped = True
            self._writer.stop()

    def __enter__(self) -> SimTimeLogger:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()


@dataclass(frozen=True)
class LogError:
    """A frame of the log the reassembler dropped, and why (a ``Reassembler.errors`` kind)."""

    kind: str
    frame: can.Message


def decode_log(path: str | Path) -> Iterator[tuple[float, codec.Transfer | LogError]]:
    """Every transfer of a CAN log (and every dropped frame), with its timestamp, in log order.

    Raises FileNotFoundError / ValueError at once for a missing file or a format
    python-can cannot read.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"CAN log {path}: no such file")
    try:
        reader = can.LogReader(path)
    except ValueError as exc:
        raise ValueError(
            f"CAN log {path}: {exc}; expected a format python-can reads (.log candump, .asc, .blf, .csv, .trc, "
            "optionally .gz)"
        ) from exc
    return _decode(reader)


def _decode(reader: can.io.generic.MessageReader) -> Iterator[tuple[float, codec.Transfer | LogError]]:
    reassembler = codec.Reassembler()
    seen = reassembler.errors.copy()
    with reader:
        frames = iter(reader)
        count = 0
        while True:
            try:
                frame = next(frames)
            except StopIteration:
                return
            except (ValueError, IndexError, KeyError, TypeError, OSError, EOFError) as exc:
                # python-can's readers raise whatever their parser hits on a line they cannot read
                raise ValueError(f"not a CAN log python-can can read: after {count} frames, "
                                 f"{type(exc).__name__}: {exc}") from None
            count += 1
            transfer = reassembler.feed(frame)
            if transfer is not None:
                yield transfer.timestamp, transfer
            if reassembler.errors != seen:
                for kind in reassembler.errors - seen:
                    yield frame.timestamp, LogError(kind, frame)
                seen = reassembler.errors.copy()


def format_transfer(timestamp: float, item: codec.Transfer | LogError) -> str:
    """One line per message: time, source node, type and field values."""
    if isinstance(item, LogError):
        frame = item.frame
        return (f"{timestamp:12.6f}  {'-':<14}  !{item.kind}  "
                f"id={frame.arbitration_id:08X} data={bytes(frame.data).hex()}")
    source = _node_name(item.source_node_id)
    if item.dest_node_id is not None:
        source += f" -> {_node_name(item.dest_node_id)}"
        kind = " request" if item.request else " response"
    else:
        kind = ""
    return f"{timestamp:12.6f}  {source:<14}  {item.type_name}{kind}  {compact(item.payload)}"


def compact(value: Any) -> str:
    """A record or dronecan value as ``name=value`` text on one line (floats with 6 significant digits)."""
    if isinstance(value, Record):
        return " ".join(f"{name}={_inner(getattr(value, name), ftype)}" for name, ftype in value._fields.items())
    if isinstance(value, CompoundValue):
        return " ".join(f"{name}={_inner(getattr(value, name))}" for name in get_fields(value)
                        if not name.startswith("_void"))
    return _inner(value)


def _inner(value: Any, ftype: Any = None) -> str:
    """One value; ``ftype`` (its DSDL type) tells a record's string-like arrays (``uint8[<=N]``)."""
    if isinstance(value, (Record, CompoundValue)):
        return "{" + compact(value) + "}"
    if isinstance(value, ArrayValue):
        if value._type.is_string_like:
            try:
                return repr(value.decode())
            except UnicodeDecodeError:
                pass
        return "[" + ", ".join(_inner(item) for item in value) + "]"
    if isinstance(value, list):
        if isinstance(ftype, dsdl.ArrayType) and ftype.is_string_like:
            try:
                return repr(bytearray(value).decode())
            except (UnicodeDecodeError, ValueError, TypeError):
                pass
        return "[" + ", ".join(_inner(item) for item in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _node_name(node_id: int) -> str:
    try:
        return f"{ids.NodeId(node_id).name}({node_id})"
    except ValueError:
        return f"node({node_id})"


def plain(value: Any, ftype: Any = None) -> Any:
    """A record or dronecan value as JSON-ready Python: dicts, lists, numbers, strings."""
    if isinstance(value, Record):
        return {name: plain(getattr(value, name), t) for name, t in value._fields.items()}
    if isinstance(value, CompoundValue):
        return {name: plain(getattr(value, name)) for name in get_fields(value) if not name.startswith("_void")}
    if isinstance(value, ArrayValue):
        if value._type.is_string_like:
            try:
                return value.decode()
            except UnicodeDecodeError:
                pass
        return [plain(item) for item in value]
    if isinstance(value, list):
        if isinstance(ftype, dsdl.ArrayType) and ftype.is_string_like:
            try:
                return bytearray(value).decode()
            except (UnicodeDecodeError, ValueError, TypeError):
                pass
        return [plain(item) for item in value]
    return value if isinstance(value, (bool, int, float, str)) or value is None else str(value)


def as_json(timestamp: float, item: codec.Transfer | LogError) -> dict[str, Any]:
    """One message (or dropped frame) of a log as a JSON object: ``bench decode --json``."""
    if isinstance(item, LogError):
        return {"time_s": timestamp, "error": item.kind, "frame_id": item.frame.arbitration_id,
                "data": bytes(item.frame.data).hex()}
    out = {"time_s": timestamp, "source": item.source_node_id, "type": item.type_name,
           "data_type_id": item.data_type_id}
    if item.dest_node_id is not None:
        out.update(dest=item.dest_node_id, kind="request" if item.request else "response")
    out["fields"] = plain(item.payload)
    return out


@dataclass(frozen=True)
class LogFilter:
    """Which messages ``bench decode`` prints: by type (full name, its last part, or data type
    id) and by source node (id or ``ids.NodeId`` name); empty means all.  Dropped frames are
    printed only without a type or node filter."""

    types: tuple[str, ...] = ()
    nodes: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "_node_ids", frozenset(_node_id(n) for n in self.nodes))

    def __call__(self, item: codec.Transfer | LogError) -> bool:
        if isinstance(item, LogError):
            return not (self.types or self.nodes)
        if self._node_ids and item.source_node_id not in self._node_ids:
            return False
        return not self.types or any(_type_matches(t, item) for t in self.types)


def _node_id(text: str) -> int:
    if text.isdigit():
        return int(text)
    try:
        return int(ids.NodeId[text.upper()])
    except KeyError:
        raise ValueError(f"--node {text!r}: expected a node id (0-127) or one of "
                         f"{', '.join(n.name.lower() for n in ids.NodeId)}") from None


def _type_matches(text: str, item: codec.Transfer) -> bool:
    if text.isdigit():
        return item.data_type_id == int(text)
    name = item.type_name
    return name == text or name.rsplit(".", 1)[-1] == text or name.endswith("." + text)


def decode_command(path: str | Path, out: TextIO = sys.stdout, *, keep: LogFilter = LogFilter(),
                   json_lines: bool = False) -> int:
    """``bench decode LOG``: print the log as decoded DroneCAN messages (or JSON Lines) and a
    summary; returns 0.  Raises ValueError for a file that is not a readable CAN log."""
    import json

    transfers, errors = 0, {}
    for timestamp, item in decode_log(path):
        if keep(item):
            print(json.dumps(as_json(timestamp, item), allow_nan=True) if json_lines
                  else format_transfer(timestamp, item),
                  file=out)
        if isinstance(item, LogError):
            errors[item.kind] = errors.get(item.kind, 0) + 1
        else:
            transfers += 1
    if not json_lines:
        summary = ", ".join(f"{kind} {count}" for kind, count in sorted(errors.items())) or "none"
        print(f"# {transfers} transfers; dropped: {summary}", file=out)
    return 0
