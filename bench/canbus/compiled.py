"""DroneCAN compound types compiled to plain-Python records.

As libcanard's and nunavut's code generators do for C (and ``namedtuple`` for
Python), :func:`record_class` turns a DSDL compound type into a class,
generated once with ``exec``:

* its instances keep the field values as plain Python values in ``__slots__``
  (bool/int/float, lists for arrays, records for nested compounds; void fields
  have no slot), cast at construction exactly as dronecan's
  ``PrimitiveValue.value`` setter and getter give them back; attributes set
  afterwards are stored as given (packing casts them again);
* ``_type`` is the dronecan ``CompoundType``, so ``get_dronecan_data_type(record)``
  works as for dronecan values; ``_mode`` is None for messages, "request" or
  "response" for services; the DSDL constants are class attributes;
* ``_pack_*`` / ``_unpack_*`` work on Python ints (:mod:`bench.canbus.payload`).

:func:`message` builds one by data type id, :func:`pack` and :func:`unpack`
give the bytes and values dronecan's ``_pack``/``_unpack`` give and fail where
they fail; the tests prove it for every message type.  A type with a union in
its tree is not compiled (:func:`supports`): it stays a dronecan value.
"""
from __future__ import annotations

import functools
import keyword
from collections.abc import Mapping
from typing import Any, Callable, ClassVar

from dronecan import dsdl
from dronecan.transport import CompoundValue, get_dronecan_data_type

from bench.canbus.messages import (
    KIND_SERVICE,
    data_type,
    dronecan_message,
    new_payload,
    values,
)
from bench.canbus.plain import (
    Plain,
    f16_bytes,
    f16_decoder,
    f16_encoder,
    f16_values,
    float_bytes,
    vector,
)
from bench.canbus.payload import add_serialisers, cast_expr, int_range, pack, zero

__all__ = ["Record", "from_dronecan", "message", "pack", "record_class", "supports", "to_dronecan", "unpack",
           "unpacker"]

_STATIC = dsdl.ArrayType.MODE_STATIC
_ARRAY_ERROR = "Array field could not be constructed from the provided value"   # dronecan's words
_MISSING = object()                                      # an argument not given


class Record:
    """A DroneCAN compound value as plain Python attributes (a generated subclass per type)."""

    __slots__ = ()
    _type: ClassVar[dsdl.CompoundType]
    _mode: ClassVar[str | None] = None
    _fields: ClassVar[dict[str, dsdl.Type]] = {}   #: field name -> DSDL type, void fields left out
    _source: ClassVar[str] = ""                     #: the generated code of the class's functions

    @classmethod
    def _cast(cls, value: Any) -> Record:
        """A compound field's value as a record of this class: from a mapping, a record, a dronecan value."""
        if isinstance(value, Mapping):
            return cls(**value)
        if type(value) is cls:
            return cls(**value._asdict())
        if isinstance(value, CompoundValue) and get_dronecan_data_type(value).full_name == cls._type.full_name:
            return from_dronecan(value)
        raise AttributeError(f"Invalid type of the value, expected {cls._type.full_name}, got {type(value)!r}")

    def _asdict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self._fields}

    def __repr__(self) -> str:
        inner = ", ".join(f"{name}={getattr(self, name)!r}" for name in self._fields)
        return f"{self._type.full_name}({inner})"

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return [getattr(self, n) for n in self._fields] == [getattr(other, n) for n in self._fields]

    __hash__ = None  # type: ignore[assignment]   # mutable


# ---------------------------------------------------------------------- public API
def supports(dtype: dsdl.CompoundType, mode: str | None = None) -> bool:
    """True when ``dtype`` (its request or response for a service) compiles: no union in its tree."""
    return _supported(dtype, mode)


def record_class(dtype: dsdl.CompoundType, mode: str | None = None) -> type[Record]:
    """The record class of a data type (compiled on first use).  ValueError for a type that does not compile."""
    if not _supported(dtype, mode):
        raise _not_compiled(dtype, mode)
    return _compile(dtype, mode)


def message(data_type_id: int, **fields: Any) -> Any:
    """A new message of the given data type id with the given field values: a record (a dronecan
    value for a type that does not compile).

    ``message(DataTypeId.ESC_RAW_COMMAND, cmd=[0, 100, -100, 0])``.  Nested
    compound fields take a mapping, arrays of compounds a list of mappings:
    ``timestamp={"usec": 10_000}``, ``commands=[{"actuator_id": 0, "command_value": 1.0}]``.
    Raises ValueError for a field the type does not have, KeyError for an unknown id.
    """
    return _builder(data_type_id)(**fields)


@functools.lru_cache(maxsize=None)
def _builder(data_type_id: int) -> Callable[..., Any]:
    dtype = data_type(data_type_id)
    if not _supported(dtype, None):
        return functools.partial(dronecan_message, data_type_id)
    return _compile(dtype, None)


def unpack(dtype: dsdl.CompoundType, data: bytes, tao: bool = True, mode: str | None = None) -> Record:
    """A record read from serialised bytes, as dronecan's ``_unpack(bits, tao)``; ValueError where it fails."""
    reader = unpacker(dtype, mode)
    if reader is None:
        raise _not_compiled(dtype, mode)
    return reader(data, tao)


@functools.lru_cache(maxsize=None)
def unpacker(dtype: dsdl.CompoundType, mode: str | None = None) -> Callable[[bytes, bool], Record] | None:
    """:func:`unpack` for one type, ``(data, tao) -> record``; None for a type that does not compile."""
    if not _supported(dtype, mode):
        return None
    cls = _compile(dtype, mode)
    with_tao, without = cls._unpack_tao, cls._unpack_plain

    def read(data: bytes, tao: bool = True) -> Record:
        return (with_tao if tao else without)(int.from_bytes(data, "big"), 8 * len(data))[0]
    return read


def to_dronecan(record: Record) -> CompoundValue:
    """The equal dronecan value (arrays trimmed to their maximum size, as ``_pack`` trims them)."""
    value = new_payload(record._type, record._mode)
    for name, ftype in record._fields.items():
        item = getattr(record, name)
        if isinstance(ftype, dsdl.CompoundType):
            item = to_dronecan(item)
        elif isinstance(ftype, dsdl.ArrayType):
            item = list(item)[:ftype.max_size]
            if isinstance(ftype.value_type, dsdl.CompoundType):
                item = [to_dronecan(x) for x in item]
        setattr(value, name, item)
    return value


def from_dronecan(value: CompoundValue) -> Record:
    """The record of a dronecan value, its fields as ``.value`` and the array items give them."""
    cls = record_class(get_dronecan_data_type(value), value._mode)
    record = object.__new__(cls)
    for name, ftype in cls._fields.items():
        field = value._fields[name]
        if isinstance(ftype, dsdl.CompoundType):
            item = from_dronecan(field)
        elif isinstance(ftype, dsdl.ArrayType):
            compound = isinstance(ftype.value_type, dsdl.CompoundType)
            item = [from_dronecan(x) for x in field] if compound else values(field)
        else:
            item = field.value
        setattr(record, name, item)
    return record


# ---------------------------------------------------------------------- compilation
def _layout(dtype: dsdl.CompoundType, mode: str | None) -> tuple[list, bool, list]:
    """(fields, is a union, constants) of a message, or of a service's request or response."""
    if dtype.kind == KIND_SERVICE:
        if mode not in ("request", "response"):
            raise ValueError(f"{dtype.full_name} is a service: mode must be 'request' or 'response', got {mode!r}")
        return getattr(dtype, f"{mode}_fields"), getattr(dtype, f"{mode}_union"), getattr(dtype, f"{mode}_constants")
    if mode is not None:
        raise ValueError(f"{dtype.full_name} is a message: mode must be None, got {mode!r}")
    return dtype.fields, dtype.union, dtype.constants


@functools.lru_cache(maxsize=None)
def _supported(dtype: dsdl.CompoundType, mode: str | None) -> bool:
    try:
        fields, union, _ = _layout(dtype, mode)
    except ValueError:
        return False
    if union or any(keyword.iskeyword(field.name) or field.name == "self" for field in fields):
        return False
    for field in fields:
        ftype = field.type.value_type if isinstance(field.type, dsdl.ArrayType) else field.type
        if isinstance(ftype, dsdl.ArrayType) or (isinstance(ftype, dsdl.CompoundType) and not _supported(ftype, None)):
            return False
    return True


class _Source:
    """Lines of generated Python, and the objects they name."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.namespace: dict[str, Any] = {"_MISSING": _MISSING, "_new": object.__new__, "_short": _short,
                                          "_from_bytes": int.from_bytes, "_refuse": _refuse}

    def ref(self, obj: Any) -> str:
        """A name for ``obj`` in the generated code."""
        name = f"_h{len(self.namespace)}"
        self.namespace[name] = obj
        return name

    def add(self, depth: int, *lines: str) -> None:
        self.lines.extend("    " * depth + line for line in lines)


@functools.lru_cache(maxsize=None)
def _compile(dtype: dsdl.CompoundType, mode: str | None) -> type[Record]:
    fields, _, constants = _layout(dtype, mode)
    named = [field for field in fields if field.name]
    src = _Source()
    src.add(0, f"def __init__(self{''.join(f', {f.name}=_MISSING' for f in named)}, **_extra):",
            "    if _extra:", "        _refuse(self, _extra)")
    for field in named:
        src.add(1, f"self.{field.name} = {_INITS[field.type.category](src, field.type, field.name)}")
    add_serialisers(src, fields, lambda ctype: _compile(ctype, None))
    source = "\n".join(src.lines)
    exec(compile(source, f"<record {dtype.full_name}{'' if mode is None else ' ' + mode}>", "exec"), src.namespace)
    ns = src.namespace
    body = {
        "__slots__": tuple(field.name for field in named), "__init__": ns["__init__"],
        "_pack_tao": ns["_pack_tao"], "_pack_plain": ns["_pack_plain"],
        "_unpack_tao": staticmethod(ns["_unpack_tao"]), "_unpack_plain": staticmethod(ns["_unpack_plain"]),
        "_type": dtype, "_mode": mode, "_fields": {field.name: field.type for field in named}, "_source": source,
        "__module__": __name__, "__doc__": f"{dtype.full_name}{'' if mode is None else ' ' + mode} (a compiled record)",
        **{constant.name: constant.value for constant in constants},
    }
    ns["_cls"] = cls = type(dtype.full_name.rsplit(".", 1)[-1], (Record,), body)
    return cls


def _not_compiled(dtype: dsdl.CompoundType, mode: str | None) -> ValueError:
    return ValueError(f"{dtype.full_name}: not compiled (a union in its tree, or mode {mode!r} does not apply)")


def _refuse(record: Record, unknown: Mapping[str, Any]) -> None:
    raise ValueError(f"{record._type.full_name} has no field {next(iter(unknown))!r}; "
                     f"its fields are {', '.join(record._fields)}")


def _short(need: int, got: int) -> None:
    raise ValueError(f"Not enough bits; need {need} but got {max(0, got)}")


# ---------------------------------------------------------------------- construction: each field cast
def _init_primitive(src: _Source, ptype: dsdl.PrimitiveType, name: str) -> str:
    return f"{zero(ptype)!r} if {name} is _MISSING else {cast_expr(src, ptype, name)}"


def _init_compound(src: _Source, ctype: dsdl.CompoundType, name: str) -> str:
    cls = src.ref(_compile(ctype, None))
    return f"{cls}() if {name} is _MISSING else {cls}(**{name}) if {name}.__class__ is dict else {cls}._cast({name})"


def _init_array(src: _Source, atype: dsdl.ArrayType, name: str) -> str:
    item_type = atype.value_type
    if isinstance(item_type, dsdl.CompoundType):
        cls = _compile(item_type, None)
        cast = list_caster(atype, lambda values: [cls._cast(x) for x in values], cls, wrap=False)
        each = f"{src.ref(cls)}()"
    else:
        nothing = zero(item_type)
        cast, each = list_caster(atype, primitive_items(item_type, atype.max_size), lambda: nothing), repr(nothing)
    initial = f"[{each} for _ in range({atype.max_size})]" if atype.mode == _STATIC else "[]"
    return f"{initial} if {name} is _MISSING else {src.ref(cast)}({name})"


#: The construction cast of each DSDL category (void fields have none).
_INITS: dict[int, Callable[[_Source, Any, str], str]] = {
    dsdl.Type.CATEGORY_PRIMITIVE: _init_primitive, dsdl.Type.CATEGORY_COMPOUND: _init_compound,
    dsdl.Type.CATEGORY_ARRAY: _init_array,
}


def list_caster(atype: dsdl.ArrayType, items: Callable[[list], list], default: Callable[[], Any],
                wrap: bool = True) -> Callable[[Any], list]:
    """An array field's value as a list: ``items`` casts them (``wrap``: its errors raised as
    AttributeError, as dronecan raises them); a dynamic array refuses more than ``max_size``
    (AttributeError, as dronecan); a static array is padded with ``default()``."""
    size, static = atype.max_size, atype.mode == _STATIC

    def cast(value: Any) -> list:
        if value.__class__ is not list:
            value = _listed(atype, value)
        if len(value) > size:
            raise AttributeError(_ARRAY_ERROR, IndexError(f"Array already full (max size {size})"))
        try:
            out = items(value)
        except Exception as exc:
            if not wrap:
                raise
            raise AttributeError(_ARRAY_ERROR, exc) from exc
        if static and len(out) < size:
            out.extend(default() for _ in range(size - len(out)))
        return out
    return cast


def _listed(atype: dsdl.ArrayType, value: Any) -> list:
    """Any iterable as a list; a string as its UTF-8 bytes for a string-like array (``uint8[<=N]``)."""
    if isinstance(value, str):
        if not atype.is_string_like:
            raise AttributeError(_ARRAY_ERROR, ValueError("encode() can be used only with string-like arrays"))
        value = value.encode("utf-8")
    try:
        return list(value)
    except TypeError as exc:
        raise AttributeError(_ARRAY_ERROR, exc) from exc


def primitive_items(ptype: dsdl.PrimitiveType, size: int) -> Callable[[list], list]:
    """The items of a primitive array (a list) cast as dronecan casts them; float arrays of
    ``size`` items through bound structs."""
    plain = Plain(ptype)
    low, high = int_range(ptype)
    if ptype.kind == dsdl.PrimitiveType.KIND_FLOAT and ptype.bitlen == 16:
        encode, decode = f16_encoder(plain, size), f16_decoder(size)

        def convert(values: list) -> list:
            if len(values) == size:
                return decode(encode(values))
            return f16_values(f16_bytes(values, plain))
    elif ptype.kind == dsdl.PrimitiveType.KIND_FLOAT:
        code = "f" if ptype.bitlen == 32 else "d"

        def convert(values: list) -> list:
            return list(vector(code, len(values)).unpack(float_bytes(values, plain)))
    elif ptype.kind == dsdl.PrimitiveType.KIND_BOOLEAN:
        def convert(values: list) -> list:
            return [v if v.__class__ is bool else plain.cast(v) for v in values]
    else:
        def convert(values: list) -> list:
            return [v if v.__class__ is int and low <= v <= high else plain.cast(v) for v in values]
    return convert
