"""DroneCAN data types, dronecan message values, and the casts of primitive values, with ``dronecan``.

* :func:`register_vendor_types` puts the vendor namespace ``udrobot``
  (``bench/canbus/dsdl``) into ``dronecan.DATATYPES`` the way
  ``dronecan.load_dsdl`` does, without reading the user's home directory;
* :func:`data_type` finds a type by data type id (``ids.DataTypeId``);
* :func:`dronecan_message` / :func:`new_payload` build dronecan values (for the
  types :mod:`bench.canbus.compiled` does not compile, and for tools and tests);
* the casts of primitive values that :mod:`bench.canbus.plain` builds on
  (float16 as dronecan's ``PrimitiveValue`` does it, fast).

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
from typing import Any, Callable, Mapping

import dronecan
from dronecan import dsdl
from dronecan.transport import (
    ArrayValue,
    CompoundValue,
    PrimitiveValue,
    cast,
    f32_from_f16,
    get_dronecan_data_type,
    get_fields,
)

from bench.canbus import ids

KIND_MESSAGE = dsdl.CompoundType.KIND_MESSAGE
KIND_SERVICE = dsdl.CompoundType.KIND_SERVICE
_SATURATED = dsdl.PrimitiveType.CAST_MODE_SATURATED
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
        raise KeyError(f"no DroneCAN {'message' if kind == KIND_MESSAGE else 'service'} "
                       f"with data type id {data_type_id}")
    return dtype


def dronecan_message(data_type_id: int, **fields: Any) -> CompoundValue:
    """A new dronecan value of the given data type id with the given field values.

    What :func:`bench.canbus.compiled.message` builds for the types it does not
    compile.  Nested compound fields take a mapping, arrays of compounds a list of
    mappings.  Raises ValueError for a field the type does not have.
    """
    payload = new_payload(data_type(data_type_id))
    assign(payload, fields)
    return payload


def assign(payload: CompoundValue, fields: Mapping[str, Any]) -> CompoundValue:
    """Set fields of a dronecan value by name (mappings for nested compounds), as ``setattr`` does."""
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
        elif isinstance(target, ArrayValue) and isinstance(target._type.value_type, dsdl.CompoundType):
            item_type = target._type.value_type
            setattr(payload, name, [
                assign(new_payload(item_type), item) if isinstance(item, Mapping) else item for item in value
            ])
        else:
            setattr(payload, name, value)
    return payload


def values(array: ArrayValue | list) -> list:
    """``list(array)`` of an array of primitives: the items as ``ArrayValue.__getitem__`` gives them
    (0 for an item without bits), without the sequence protocol's per-item calls.  A record's
    array (a list) comes back as a copy."""
    if type(array) is list:
        return array.copy()
    if not isinstance(array, ArrayValue):
        return list(array)
    items = array._ArrayValue__items
    if not all(isinstance(item, PrimitiveValue) for item in items):
        return list(array)
    return [item.value if item._bits else 0 for item in items]


def _is_float16(ptype: Any) -> bool:
    return ptype.kind == dsdl.PrimitiveType.KIND_FLOAT and ptype.bitlen == 16


_F32 = struct.Struct("=f")
_U32 = struct.Struct("=I")
_F32_INF = 255 << 23
_F16_INF = 31 << 23
_F16_MAGIC = _F32.unpack(_U32.pack(15 << 23))[0]   # 2**-112
_F16_REBIAS = 112 << 23                           # the exponent change of that product
_F16_NORMAL = 113 << 23                           # smallest float32 whose product stays normal


_F16 = struct.Struct("<e")
_U16 = struct.Struct("<H")


def f16_from_f32(value: float) -> int:
    """``dronecan.transport.f16_from_f32`` (libuavcan's rounding), bit for bit, without its object churn."""
    (u,) = _U32.unpack(_F32.pack(float(value)))
    sign = u & 0x80000000
    u ^= sign
    if u >= _F32_INF:  # Inf or NaN
        out = 0x7FFF if u > _F32_INF else 0x7C00
    elif u >= _F16_NORMAL:  # the product by the magic number is a normal float32: exact, an exponent shift
        out = (min((u & 0xFFFFF000) - _F16_REBIAS + 0x1000, _F16_INF) >> 13) & 0xFFFF
    else:
        (u,) = _U32.unpack(_F32.pack(_F32.unpack(_U32.pack(u & 0xFFFFF000))[0] * _F16_MAGIC))
        u = min(u + 0x1000, _F16_INF)
        out = (u >> 13) & 0xFFFF
    return out | (sign >> 16) & 0xFFFF


def set_float16(item: PrimitiveValue, value: float) -> None:
    """``item.value = value`` for a float16 field: same cast, same bits, fifteen times faster."""
    ptype = item._type
    if ptype.cast_mode == _SATURATED:       # dronecan's cast(), inline
        low, high = ptype.value_range
        if value > high:
            value = high
        elif value < low:
            value = low
    else:
        value = cast(value, ptype)
    item._bits = format(f16_from_f32(value), "016b")


def new_payload(dtype: dsdl.CompoundType, mode: str | None = None) -> CompoundValue:
    """A default-valued instance of ``dtype``: ``dtype(_mode=mode)``, only faster."""
    return _maker(dtype, mode)()


class Float16Value(PrimitiveValue):
    """dronecan's ``PrimitiveValue`` of a float16 field, with its ``value`` converted on ``struct``.

    Reading: IEEE half to float as ``dronecan.transport.f32_from_f16`` does
    (NaNs, whose payload ``struct`` does not keep, still go through dronecan);
    writing: :func:`set_float16`.  The tests prove both equal to stock
    dronecan for every one of the 65536 bit patterns.
    """

    @property
    def value(self) -> float | None:
        bits = self._bits
        if not bits:
            return None
        word = int(bits, 2)
        if word & 0x7C00 == 0x7C00 and word & 0x03FF:        # NaN
            return f32_from_f16(word)
        return _F16.unpack(_U16.pack(word))[0]

    @value.setter
    def value(self, new_value: float) -> None:
        if new_value is None:
            raise ValueError("Can't serialize a None value")
        set_float16(self, new_value)


@functools.lru_cache(maxsize=None)
def _prototype(dtype: dsdl.CompoundType, mode: str | None) -> CompoundValue:
    return _fast_float16(CompoundValue(dtype, _mode=mode))


def _fast_float16(value: Any) -> Any:
    """Turn the float16 fields of a fresh value into :class:`Float16Value` (in place)."""
    if type(value) is PrimitiveValue and _is_float16(value._type):
        value.__class__ = Float16Value
    for child in value.__dict__.get("_fields", {}).values():
        _fast_float16(child)
    for child in value.__dict__.get("_ArrayValue__items", ()):
        _fast_float16(child)
    return value


@functools.lru_cache(maxsize=None)
def _maker(dtype: dsdl.CompoundType, mode: str | None) -> Callable[[], CompoundValue]:
    return _cloner(_prototype(dtype, mode))


def _cloner(value: Any) -> Callable[[], Any]:
    """A function making deep copies of ``value`` (never changed afterwards), sharing its type objects.

    Each level is compiled once, so a copy is object creation and dict copies only.
    """
    cls, state = value.__class__, value.__dict__
    fields, items = state.get("_fields"), state.get("_ArrayValue__items")
    if fields is not None:
        base = {k: v for k, v in state.items() if k != "_fields"}
        makers = [(name, _cloner(child)) for name, child in fields.items()]

        def compound() -> Any:
            new = object.__new__(cls)
            own = new.__dict__           # CompoundValue.__setattr__ would take __dict__ for a field
            own.update(base)
            own["_fields"] = collections.OrderedDict([(name, make()) for name, make in makers])
            return new
        return compound
    if items is not None:
        base = {k: v for k, v in state.items() if k != "_ArrayValue__items"}
        item_makers = [_cloner(item) for item in items]

        def array() -> Any:
            new = object.__new__(cls)
            new.__dict__ = {**base, "_ArrayValue__items": [make() for make in item_makers]}
            return new
        return array

    def leaf() -> Any:
        new = object.__new__(cls)
        new.__dict__ = state.copy()
        return new
    return leaf
