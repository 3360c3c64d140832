"""DroneCAN data types and message values, with the ``dronecan`` package.

* :func:`register_vendor_types` puts the vendor namespace ``udrobot``
  (``bench/canbus/dsdl``) into ``dronecan.DATATYPES`` the way
  ``dronecan.load_dsdl`` does, without reading the user's home directory;
* :func:`message` builds a message by data type id (``ids.DataTypeId``);
* :func:`payload_bytes` serialises one (dronecan's ``_pack``).

Speed: dronecan builds values field by field and converts float16 with a
pure-Python port of libuavcan's routine (about 15 us per value).  Here new
values are cloned from a per-type prototype, float16 fields are converted by
the same routine on ``struct`` (bit for bit), and bit strings go through
``int``.  The tests prove all of it equal to stock dronecan.
"""
from __future__ import annotations

import collections
import functools
import struct
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import dronecan
from dronecan import dsdl
from dronecan.transport import ArrayValue, CompoundValue, PrimitiveValue, cast, get_dronecan_data_type, get_fields

from bench.canbus import ids

KIND_MESSAGE = dsdl.CompoundType.KIND_MESSAGE
KIND_SERVICE = dsdl.CompoundType.KIND_SERVICE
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
    return bytes_from_bits(bits)


def bytes_from_bits(bits: str) -> bytes:
    """``dronecan.transport.bytes_from_bits`` (zero-padded to whole bytes), through ``int``."""
    if len(bits) & 7:
        bits += "0" * (8 - (len(bits) & 7))
    return int(bits, 2).to_bytes(len(bits) // 8, "big") if bits else b""


def bits_from_bytes(data: bytes) -> str:
    """``dronecan.transport.bits_from_bytes``, through ``int``."""
    return format(int.from_bytes(data, "big"), f"0{8 * len(data)}b") if data else ""
