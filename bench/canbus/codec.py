"""DroneCAN (UAVCAN v0) messages to CAN frames and back, with the ``dronecan`` package.

``dronecan`` owns the data types (DSDL) and their serialisation; python-can moves
the frames.  This module adds what the bench needs around them:

* :func:`register_vendor_types` puts the vendor namespace ``udrobot``
  (``bench/canbus/dsdl``) into ``dronecan.DATATYPES`` the way
  ``dronecan.load_dsdl`` does, without reading the user's home directory;
* :func:`message` builds a message by data type id (``ids.DataTypeId``);
* :func:`encode` turns a message into classic 8-byte CAN frames (tail byte,
  transfer id, toggle, transfer CRC for multi-frame transfers);
* :class:`Reassembler` turns frames back into :class:`Transfer` objects and
  counts what it has to drop instead of raising.

Speed: dronecan's CRC and bit-string helpers are pure Python.  Here the
transfer CRC (CRC-16-CCITT-FALSE seeded with the data type's ``base_crc``) is
``binascii.crc_hqx``, bytes/bit strings convert through ``int``, and new
payload objects are cloned from a per-type prototype instead of being built
field by field.  The tests prove every frame and every decoded value equal to
stock dronecan (``Transfer.to_frames`` / ``Transfer.from_frames``);
``Reassembler(stock=True)`` decodes with stock dronecan itself.
"""
from __future__ import annotations

import binascii
import collections
import functools
import logging
import struct
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import can
import dronecan
from dronecan import dsdl
from dronecan.transport import ArrayValue, CompoundValue, PrimitiveValue, cast, get_dronecan_data_type, get_fields

from bench.canbus import ids

log = logging.getLogger(__name__)

KIND_MESSAGE = dsdl.CompoundType.KIND_MESSAGE
KIND_SERVICE = dsdl.CompoundType.KIND_SERVICE
#: Payload bytes per classic CAN frame (the eighth byte is the tail byte).
FRAME_PAYLOAD = 7
_VENDOR_NAMES = tuple(name for name in ids.TYPE_NAMES.values() if not name.startswith("uavcan."))


def vendor_dsdl_dir() -> Path:
    """The packaged vendor namespace directory (``bench/canbus/dsdl/udrobot``)."""
    return Path(str(resources.files("bench.canbus") / "dsdl" / "udrobot"))


def register_vendor_types(namespace_dir: str | Path | None = None) -> None:
    """Parse a vendor DSDL namespace and register its types with dronecan.

    Does what ``dronecan.load_dsdl`` does for each type (``TYPENAMES``,
    ``DATATYPES``, ``base_crc``, ``_instantiate``) but never looks into the
    home directory.  Idempotent: returns at once when the types are known.
    Raises ValueError when a data type id is already taken by another type.
    """
    if namespace_dir is None:
        if all(name in dronecan.TYPENAMES for name in _VENDOR_NAMES):
            return
        namespace_dir = vendor_dsdl_dir()
    standard = Path(str(resources.files("dronecan") / "dsdl_specs" / "uavcan"))
    for dtype in dsdl.parse_namespaces([str(namespace_dir)], [str(standard)]):
        known = dronecan.TYPENAMES.get(dtype.full_name)
        if known is not None and known.get_data_type_signature() == dtype.get_data_type_signature():
            continue
        if dtype.default_dtid is not None:
            taken = dronecan.DATATYPES.get((dtype.default_dtid, dtype.kind))
            if taken is not None and taken.full_name != dtype.full_name:
                raise ValueError(
                    f"{namespace_dir}: data type id {dtype.default_dtid} of {dtype.full_name} "
                    f"is already used by {taken.full_name}"
                )
            dtype.base_crc = dsdl.crc16_from_bytes(dtype.get_data_type_signature().to_bytes(8, "little"))
            dronecan.DATATYPES[(dtype.default_dtid, dtype.kind)] = dtype
        dtype._instantiate = functools.partial(CompoundValue, dtype)
        dronecan.TYPENAMES[dtype.full_name] = dtype


def data_type(data_type_id: int, kind: int = KIND_MESSAGE) -> dsdl.CompoundType:
    """The dronecan type of a data type id (standard or vendor)."""
    dtype = dronecan.DATATYPES.get((int(data_type_id), kind))
    if dtype is None:
        register_vendor_types()
        dtype = dronecan.DATATYPES.get((int(data_type_id), kind))
    if dtype is None:
        raise KeyError(f"no DroneCAN {'message' if kind == KIND_MESSAGE else 'service'} with data type id {data_type_id}")
    return dtype


def message(data_type_id: int, **fields: Any) -> CompoundValue:
    """A new message of the given data type id with the given field values.

    ``message(DataTypeId.ESC_RAW_COMMAND, cmd=[0, 100, -100, 0])``.  Nested
    compound fields take a mapping, arrays of compounds a list of mappings:
    ``timestamp={"usec": 10_000}``, ``commands=[{"actuator_id": 0, "command_value": 1.0}]``.
    Raises ValueError for a field the type does not have.
    """
    payload = new_payload(data_type(data_type_id))
    assign(payload, fields)
    return payload


def assign(payload: CompoundValue, fields: Mapping[str, Any]) -> CompoundValue:
    """Set fields of a dronecan value by name (mappings for nested compounds)."""
    own = get_fields(payload)
    for name, value in fields.items():
        if name not in own:
            raise ValueError(
                f"{get_dronecan_data_type(payload).full_name} has no field {name!r}; "
                f"its fields are {', '.join(n for n in own if not n.startswith('_void'))}"
            )
        target = own[name]
        if isinstance(value, Mapping) and isinstance(target, CompoundValue):
            assign(target, value)
        elif isinstance(target, PrimitiveValue) and _is_float16(target._type):
            set_float16(target, value)
        elif (
            isinstance(target, ArrayValue)
            and target._type.mode == dsdl.ArrayType.MODE_STATIC
            and isinstance(target._type.value_type, dsdl.PrimitiveType)
            and _is_float16(target._type.value_type)
            and len(value) == target._type.max_size
        ):
            for item, number in zip(target._ArrayValue__items, value):
                set_float16(item, number)
        elif isinstance(target, ArrayValue) and isinstance(target._type.value_type, dsdl.CompoundType):
            item_type = target._type.value_type
            setattr(payload, name, [
                assign(new_payload(item_type), item) if isinstance(item, Mapping) else item for item in value
            ])
        else:
            setattr(payload, name, value)
    return payload


def _is_float16(ptype: Any) -> bool:
    return ptype.kind == dsdl.PrimitiveType.KIND_FLOAT and ptype.bitlen == 16


_F32 = struct.Struct("=f")
_U32 = struct.Struct("=I")
_F32_INF = 255 << 23
_F16_INF = 31 << 23
_F16_MAGIC = _F32.unpack(_U32.pack(15 << 23))[0]


def f16_from_f32(value: float) -> int:
    """``dronecan.transport.f16_from_f32`` (libuavcan's rounding), bit for bit, without its object churn."""
    (u,) = _U32.unpack(_F32.pack(float(value)))
    sign = u & 0x80000000
    u ^= sign
    if u >= _F32_INF:  # Inf or NaN
        out = 0x7FFF if u > _F32_INF else 0x7C00
    else:
        (u,) = _U32.unpack(_F32.pack(_F32.unpack(_U32.pack(u & 0xFFFFF000))[0] * _F16_MAGIC))
        u = min(u + 0x1000, _F16_INF)
        out = (u >> 13) & 0xFFFF
    return out | (sign >> 16) & 0xFFFF


def set_float16(item: PrimitiveValue, value: float) -> None:
    """``item.value = value`` for a float16 field: same cast, same bits, fifteen times faster."""
    item._bits = format(f16_from_f32(cast(value, item._type)), "016b")


def new_payload(dtype: dsdl.CompoundType, mode: str | None = None) -> CompoundValue:
    """A default-valued instance of ``dtype``: ``dtype(_mode=mode)``, only faster."""
    return _clone(_prototype(dtype, mode))


@functools.lru_cache(maxsize=None)
def _prototype(dtype: dsdl.CompoundType, mode: str | None) -> CompoundValue:
    return CompoundValue(dtype, _mode=mode)


def _clone(value: Any) -> Any:
    """Deep copy of a dronecan value sharing its (immutable) type objects."""
    state = value.__dict__.copy()
    fields = state.get("_fields")
    if fields is not None:
        state["_fields"] = collections.OrderedDict([(k, _clone(v)) for k, v in fields.items()])
    items = state.get("_ArrayValue__items")
    if items is not None:
        state["_ArrayValue__items"] = [_clone(item) for item in items]
    new = object.__new__(value.__class__)
    new.__dict__.update(state)
    return new


# ---------------------------------------------------------------------- serialisation
def payload_bytes(payload: CompoundValue) -> bytes:
    """The serialised payload (tail array optimisation on, as for classic CAN)."""
    bits = payload._pack(tao=True)
    return _bytes_from_bits(bits)


def _bytes_from_bits(bits: str) -> bytes:
    if len(bits) & 7:
        bits += "0" * (8 - (len(bits) & 7))
    return int(bits, 2).to_bytes(len(bits) // 8, "big") if bits else b""


def _bits_from_bytes(data: bytes) -> str:
    return format(int.from_bytes(data, "big"), f"0{8 * len(data)}b") if data else ""


def transfer_crc(payload: bytes, base_crc: int) -> int:
    """CRC-16-CCITT-FALSE of a multi-frame payload seeded with the type's base CRC."""
    return binascii.crc_hqx(payload, base_crc)


def frame_data(payload: bytes, base_crc: int, transfer_id: int) -> list[bytes]:
    """The data bytes of each frame of one transfer (CRC prepended when multi-frame)."""
    tid = transfer_id & 0x1F
    if len(payload) <= FRAME_PAYLOAD:
        return [payload + bytes((0xC0 | tid,))]
    crc = transfer_crc(payload, base_crc)
    data = bytes((crc & 0xFF, crc >> 8)) + payload
    frames, toggle = [], 0
    for start in range(0, len(data), FRAME_PAYLOAD):
        tail = (0x80 if start == 0 else 0) | (0x40 if start + FRAME_PAYLOAD >= len(data) else 0) | toggle | tid
        frames.append(data[start:start + FRAME_PAYLOAD] + bytes((tail,)))
        toggle ^= 0x20
    return frames


def encode(payload: CompoundValue, *, source_node_id: int, transfer_id: int, priority: int) -> list[can.Message]:
    """The classic CAN frames (29-bit ids) of one message transfer."""
    dtype = get_dronecan_data_type(payload)
    if dtype.kind != KIND_MESSAGE or dtype.default_dtid is None:
        raise ValueError(f"encode: {dtype.full_name} is not a message type with a data type id")
    if not 1 <= source_node_id <= 127:
        raise ValueError(f"encode: source_node_id must be 1..127, got {source_node_id}")
    if not 0 <= priority <= 31:
        raise ValueError(f"encode: priority must be 0..31, got {priority}")
    can_id = (priority << 24) | (dtype.default_dtid << 8) | source_node_id
    return [
        can.Message(arbitration_id=can_id, is_extended_id=True, data=data)
        for data in frame_data(payload_bytes(payload), dtype.base_crc, transfer_id)
    ]


# ---------------------------------------------------------------------- reception
@dataclass
class Transfer:
    """One complete DroneCAN transfer received from the bus."""

    data_type_id: int
    source_node_id: int
    transfer_id: int
    priority: int
    payload: Any                      #: dronecan CompoundValue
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
    ``truncated``     empty frame, short non-final frame, multi-frame transfer without CRC;
    ``toggle``        first frame with its toggle bit set;
    ``missing_frame`` continuation frame with the wrong toggle (a frame was lost),
                      continuation without a first frame, first frame while the
                      previous transfer of the same id was not finished;
    ``crc``           transfer CRC mismatch;
    ``unknown_type``  data type id dronecan does not know;
    ``decode``        the payload does not deserialise.

    ``stock=True`` decodes complete transfers with ``dronecan.transport.Transfer.from_frames``.
    """

    def __init__(self, *, stock: bool = False) -> None:
        self.errors: collections.Counter[str] = collections.Counter()
        self._stock = stock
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
            if self._partial.pop(key, None) is not None:
                self._error("missing_frame", msg)
            if toggle:
                if not end:
                    self._partial[key] = _Partial([], 0, msg.timestamp, dropped=True)
                return self._error("toggle", msg)
            if end:
                return self._complete(can_id, tail, [data[:-1]], msg.timestamp, msg)
            if len(data) != 8:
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
        if toggle != partial.toggle or (not end and len(data) != 8):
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

    def _fast_decode(self, dtype, chunks: list, request: bool | None, msg: can.Message) -> CompoundValue | None:
        data = b"".join(chunks)
        if len(chunks) > 1:
            if len(data) < 2:
                return self._error("truncated", msg)
            if data[0] | (data[1] << 8) != transfer_crc(data[2:], dtype.base_crc):
                return self._error("crc", msg, dtype.full_name)
            data = data[2:]
        mode = None if request is None else ("request" if request else "response")
        payload = new_payload(dtype, mode)
        try:
            payload._unpack(_bits_from_bytes(data), True)
        except Exception as exc:  # malformed payloads must never be fatal
            return self._error("decode", msg, f"{dtype.full_name}: {exc}")
        return payload

    def _stock_decode(self, can_id: int, chunks: list, tail: int, msg: can.Message) -> CompoundValue | None:
        count = len(chunks)
        frames = []
        for index, chunk in enumerate(chunks):
            bits = (0x80 if index == 0 else 0) | (0x40 if index == count - 1 else 0) | (0x20 if index & 1 else 0)
            frames.append(dronecan.transport.Frame(can_id, chunk + bytes((bits | (tail & 0x1F),))))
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
        level = logging.WARNING if self.errors[kind] == 1 else logging.DEBUG  # warn once per kind
        log.log(level, "dropped frame/transfer (%s%s): %s", kind, f", {detail}" if detail else "", msg)
        return None
