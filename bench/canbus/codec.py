"""DroneCAN (UAVCAN v0) transfers to CAN frames and back, with the ``dronecan`` package.

``dronecan`` owns the data types (DSDL) (:mod:`bench.canbus.messages`), which
:mod:`bench.canbus.compiled` turns into plain-Python records serialised on ints
(:mod:`bench.canbus.payload`); python-can moves the frames.  This module:

* :func:`encode` turns a message into CAN frames (tail byte, transfer id,
  toggle, transfer CRC for multi-frame transfers), exactly as
  ``dronecan.transport.Transfer.to_frames`` does: classic 8-byte frames, or
  with ``fd=True`` DroneCAN over CAN FD (frames of up to 64 bytes padded to a
  valid FD length, tail array optimisation off), as ArduPilot and AP_Periph
  speak it on an FD bus;
* :class:`Reassembler` turns frames of either kind back into :class:`Transfer`
  objects, as ``Transfer.from_frames`` does (payloads as records; dronecan
  values for the types that do not compile), and counts what it has to drop
  instead of raising.

Speed: the transfer CRC (CRC-16-CCITT-FALSE seeded with the data type's
``base_crc``) is ``binascii.crc_hqx`` instead of dronecan's pure-Python loop.
The tests prove every frame and every decoded value equal to stock dronecan;
``Reassembler(stock=True)`` decodes with stock dronecan itself (dronecan values).

The message helpers of :mod:`bench.canbus.compiled` (``message``, ``Record``,
``to_dronecan``, ``from_dronecan``), :mod:`bench.canbus.messages` (``data_type``,
``register_vendor_types``, ``values``, ...) and :mod:`bench.canbus.payload`
(``payload_bytes``) are available here too.
"""
from __future__ import annotations

import binascii
import bisect
import collections
import logging
from dataclasses import dataclass
from typing import Any

import can
import dronecan
from dronecan.transport import CompoundValue, get_dronecan_data_type

from bench.canbus import compiled
from bench.canbus.compiled import Record, from_dronecan, message, to_dronecan  # noqa: F401  (re-exported)
from bench.canbus.messages import (  # noqa: F401  (re-exported: the codec's public helpers)
    KIND_MESSAGE,
    KIND_SERVICE,
    assign,
    data_type,
    dronecan_message,
    f16_from_f32,
    new_payload,
    register_vendor_types,
    set_float16,
    values,
    vendor_dsdl_dir,
)
from bench.canbus.payload import payload_bytes, unpack_payload  # noqa: F401  (re-exported)
from bench.canbus.plain import bits_from_bytes  # noqa: F401  (re-exported)

log = logging.getLogger(__name__)

#: Payload bytes per classic CAN frame (the eighth byte is the tail byte).
FRAME_PAYLOAD = 7
#: Payload bytes per CAN FD frame (64 data bytes, the last one the tail byte).
FD_FRAME_PAYLOAD = 63
#: The data lengths a CAN FD frame can have (ISO 11898-1: DLC 0-15).
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def transfer_crc(payload: bytes, base_crc: int) -> int:
    """CRC-16-CCITT-FALSE of a multi-frame payload seeded with the type's base CRC."""
    return binascii.crc_hqx(payload, base_crc)


def fd_padding(payload_length: int) -> int:
    """Zero bytes appended to a CAN FD payload so that its last frame has a valid FD length.

    dronecan's arithmetic (``Transfer.to_frames``), except where it would leave
    a last frame of 63 bytes, which no DLC encodes: there one more byte makes it 64,
    as libcanard does.  Receivers ignore the padding (no tail arrays on FD).
    """
    if payload_length <= FRAME_PAYLOAD:
        return 0
    multi_frame = payload_length + 1 > FD_FRAME_PAYLOAD + 1
    total = payload_length + 1 + (2 if multi_frame else 0)
    last = total % FD_FRAME_PAYLOAD
    pad = FD_LENGTHS[bisect.bisect_left(FD_LENGTHS, last)] - last
    data = payload_length + pad + (2 if multi_frame else 0)           # bytes before the tail bytes
    if data % FD_FRAME_PAYLOAD == FD_FRAME_PAYLOAD - 1:              # dronecan: a 63-byte last frame
        pad += 1
    return pad


def frame_data(payload: bytes, base_crc: int, transfer_id: int, fd: bool = False) -> list[bytes]:
    """The data bytes of each frame of one transfer (CRC prepended when multi-frame)."""
    tid = transfer_id & 0x1F
    size = FD_FRAME_PAYLOAD if fd else FRAME_PAYLOAD
    if fd:
        payload += bytes(fd_padding(len(payload)))
    if len(payload) <= size:
        return [payload + bytes((0xC0 | tid,))]
    crc = transfer_crc(payload, base_crc)
    data = bytes((crc & 0xFF, crc >> 8)) + payload
    frames, toggle = [], 0
    for start in range(0, len(data), size):
        tail = (0x80 if start == 0 else 0) | (0x40 if start + size >= len(data) else 0) | toggle | tid
        frames.append(data[start:start + size] + bytes((tail,)))
        toggle ^= 0x20
    return frames


def encode(payload: Any, *, source_node_id: int, transfer_id: int, priority: int,
           fd: bool = False) -> list[can.Message]:
    """The CAN frames (29-bit ids) of one message transfer (a record or a dronecan value): classic,
    or CAN FD with ``fd=True``."""
    dtype = payload._type                 # get_dronecan_data_type(payload), of a record or a dronecan value
    if dtype.kind != KIND_MESSAGE or dtype.default_dtid is None:
        raise ValueError(f"encode: {dtype.full_name} is not a message type with a data type id")
    if not 1 <= source_node_id <= 127:
        raise ValueError(f"encode: source_node_id must be 1..127, got {source_node_id}")
    if not 0 <= priority <= 31:
        raise ValueError(f"encode: priority must be 0..31, got {priority}")
    can_id = (priority << 24) | (dtype.default_dtid << 8) | source_node_id
    return [
        can.Message(arbitration_id=can_id, is_extended_id=True, is_fd=fd, bitrate_switch=fd, data=data)
        for data in frame_data(payload_bytes(payload, tao=not fd), dtype.base_crc, transfer_id, fd)
    ]


# ---------------------------------------------------------------------- reception
@dataclass
class Transfer:
    """One complete DroneCAN transfer received from the bus."""

    data_type_id: int
    source_node_id: int
    transfer_id: int
    priority: int
    payload: Any                      #: a compiled record (a dronecan CompoundValue if its type does not compile)
    timestamp: float = 0.0            #: of the first frame (s; simulated time in logs)
    dest_node_id: int | None = None   #: service transfers only
    request: bool | None = None       #: service transfers only: request or response

    @property
    def type_name(self) -> str:
        return get_dronecan_data_type(self.payload).full_name


@dataclass
class _Partial:
    chunks: list
    toggle: int
    timestamp: float
    dropped: bool = False


class Reassembler:
    """Frames in, complete transfers out; one partial transfer per (CAN id, transfer id).

    Nothing raises: a frame or transfer that cannot be used is dropped and
    counted in :attr:`errors` by kind:

    ``not_dronecan``  standard-id, remote or error frame;
    ``anonymous``     anonymous message (node id allocation; not used here);
    ``truncated``     empty frame, short non-final frame (8 bytes classic, 64 FD),
                      multi-frame transfer without CRC;
    ``toggle``        first frame with its toggle bit set;
    ``missing_frame`` continuation frame with the wrong toggle (a frame was lost),
                      continuation without a first frame, first frame while the
                      previous transfer of the same id was not finished;
    ``crc``           transfer CRC mismatch;
    ``unknown_type``  data type id dronecan does not know;
    ``decode``        the payload does not deserialise.

    Payloads are records of :mod:`bench.canbus.compiled` (dronecan values for the types
    that do not compile); ``stock=True`` decodes complete transfers with
    ``dronecan.transport.Transfer.from_frames`` (dronecan values).  ``warn=False`` logs
    drops at DEBUG level only: for a reassembler that predicts what another node gets.
    """

    def __init__(self, *, stock: bool = False, warn: bool = True) -> None:
        self.errors: collections.Counter[str] = collections.Counter()
        self._stock = stock
        self._warn = warn
        self._partial: dict[int, _Partial] = {}
        register_vendor_types()

    def feed(self, msg: can.Message) -> Transfer | None:
        """Take one frame; the decoded transfer when this frame completes one."""
        if not msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame:
            return self._error("not_dronecan", msg)
        data = bytes(msg.data)
        if not data:
            return self._error("truncated", msg)
        can_id, tail = msg.arbitration_id, data[-1]
        if not can_id & 0x7F and not can_id & 0x80:
            return self._error("anonymous", msg)
        key = ((can_id & 0xFFFFFF) << 5) | (tail & 0x1F)
        start, end, toggle = tail & 0x80, tail & 0x40, tail & 0x20
        if start:
            unfinished = self._partial.pop(key, None)
            if unfinished is not None and not unfinished.dropped:  # a dropped one was counted already
                self._error("missing_frame", msg)
            if toggle:
                if not end:
                    self._partial[key] = _Partial([], 0, msg.timestamp, dropped=True)
                return self._error("toggle", msg)
            if end:
                return self._complete(can_id, tail, [data[:-1]], msg.timestamp, msg)
            if len(data) != (64 if msg.is_fd else 8):
                return self._error("truncated", msg)
            self._partial[key] = _Partial([data[:-1]], 0x20, msg.timestamp)
            return None
        partial = self._partial.get(key)
        if partial is None:
            return self._error("missing_frame", msg)
        if end:
            del self._partial[key]
        if partial.dropped:
            return None
        if toggle != partial.toggle or (not end and len(data) != (64 if msg.is_fd else 8)):
            partial.dropped = True
            return self._error("missing_frame" if toggle != partial.toggle else "truncated", msg)
        partial.chunks.append(data[:-1])
        partial.toggle ^= 0x20
        if end:
            return self._complete(can_id, tail, partial.chunks, partial.timestamp, msg)
        return None

    def _complete(self, can_id: int, tail: int, chunks: list, timestamp: float, msg: can.Message) -> Transfer | None:
        service = bool(can_id & 0x80)
        if service:
            dtid, request, dest = (can_id >> 16) & 0xFF, bool(can_id & 0x8000), (can_id >> 8) & 0x7F
        else:
            dtid, request, dest = (can_id >> 8) & 0xFFFF, None, None
        dtype = dronecan.DATATYPES.get((dtid, KIND_SERVICE if service else KIND_MESSAGE))
        if dtype is None:
            return self._error("unknown_type", msg, f"data type id {dtid}")
        if self._stock:
            payload = self._stock_decode(can_id, chunks, tail, msg)
        else:
            payload = self._fast_decode(dtype, chunks, request, msg)
        if payload is None:
            return None
        return Transfer(dtid, can_id & 0x7F, tail & 0x1F, (can_id >> 24) & 0x1F, payload, timestamp, dest, request)

    def _fast_decode(self, dtype, chunks: list, request: bool | None, msg: can.Message) -> Any:
        data = b"".join(chunks)
        if len(chunks) > 1:
            if len(data) < 2:
                return self._error("truncated", msg)
            if data[0] | (data[1] << 8) != transfer_crc(data[2:], dtype.base_crc):
                return self._error("crc", msg, dtype.full_name)
            data = data[2:]
        mode = None if request is None else ("request" if request else "response")
        unpack = compiled.unpacker(dtype, mode)
        try:
            if unpack is not None:
                return unpack(data, not msg.is_fd)                     # tail arrays: classic frames only
            return unpack_payload(new_payload(dtype, mode), data, tao=not msg.is_fd)
        except Exception as exc:  # malformed payloads must never be fatal
            return self._error("decode", msg, f"{dtype.full_name}: {exc}")

    def _stock_decode(self, can_id: int, chunks: list, tail: int, msg: can.Message) -> CompoundValue | None:
        count = len(chunks)
        frames = []
        for index, chunk in enumerate(chunks):
            bits = (0x80 if index == 0 else 0) | (0x40 if index == count - 1 else 0) | (0x20 if index & 1 else 0)
            frames.append(dronecan.transport.Frame(can_id, chunk + bytes((bits | (tail & 0x1F),)), canfd=msg.is_fd))
        transfer = dronecan.transport.Transfer()
        try:
            transfer.from_frames(frames)
        except dronecan.transport.TransferError as exc:
            return self._error("crc" if "CRC" in str(exc) else "decode", msg, str(exc))
        except Exception as exc:
            return self._error("decode", msg, str(exc))
        return transfer.payload

    def _error(self, kind: str, msg: can.Message, detail: str = "") -> None:
        self.errors[kind] += 1
        level = logging.WARNING if self._warn and self.errors[kind] == 1 else logging.DEBUG  # warn once per kind
        log.log(level, "dropped frame/transfer (%s%s): %s", kind, f", {detail}" if detail else "", msg)
        return None
