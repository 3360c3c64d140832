"""Random DroneCAN values and comparison helpers shared by the codec, compiled, fast-path and log tests."""
from __future__ import annotations

import random
import struct

import dronecan
from dronecan import dsdl
from dronecan.transport import ArrayValue, CompoundValue

from bench.canbus import codec, compiled

MESSAGE_TYPES = sorted(
    (dtype for (dtid, kind), dtype in dronecan.DATATYPES.items() if kind == codec.KIND_MESSAGE),
    key=lambda t: t.default_dtid,
)


SERVICE_TYPES = sorted(
    (dtype for (dtid, kind), dtype in dronecan.DATATYPES.items() if kind == codec.KIND_SERVICE),
    key=lambda t: t.default_dtid,
)


# ---------------------------------------------------------------------- random values of any type
def random_primitive(ptype, rnd: random.Random):
    if ptype.kind == dsdl.PrimitiveType.KIND_BOOLEAN:
        return rnd.random() < 0.5
    if ptype.kind == dsdl.PrimitiveType.KIND_UNSIGNED_INT:
        return rnd.getrandbits(ptype.bitlen)
    if ptype.kind == dsdl.PrimitiveType.KIND_SIGNED_INT:
        return rnd.getrandbits(ptype.bitlen) - (1 << (ptype.bitlen - 1))
    scale = 1000.0 if ptype.bitlen == 16 else 1e6
    return rnd.uniform(-scale, scale)


def random_field(ftype, rnd: random.Random):
    if isinstance(ftype, dsdl.PrimitiveType):
        return random_primitive(ftype, rnd)
    if isinstance(ftype, dsdl.ArrayType):
        size = ftype.max_size if ftype.mode == dsdl.ArrayType.MODE_STATIC else rnd.randint(0, min(ftype.max_size, 12))
        return [random_field(ftype.value_type, rnd) for _ in range(size)]
    return random_compound(ftype, rnd)


def random_compound(dtype, rnd: random.Random, mode: str | None = None) -> CompoundValue:
    value = CompoundValue(dtype, _mode=mode)  # stock construction on purpose
    if mode == "request":
        fields, union = dtype.request_fields, dtype.request_union
    elif mode == "response":
        fields, union = dtype.response_fields, dtype.response_union
    else:
        fields, union = dtype.fields, dtype.union
    fields = [f for f in fields if not isinstance(f.type, dsdl.VoidType)]
    if union and fields:
        fields = [rnd.choice(fields)]
    for field in fields:
        setattr(value, field.name, random_field(field.type, rnd))
    return value


def tree(value):
    """The plain values of a record or of a stock value: floats by their bits, bools apart from ints."""
    if isinstance(value, compiled.Record):
        return value._type.full_name, [(name, tree(getattr(value, name))) for name in value._fields]
    if isinstance(value, CompoundValue):
        if value._is_union:
            return repr(value)
        return value._type.full_name, [(name, tree(getattr(value, name))) for name in value._fields
                                       if not name.startswith("_void")]
    if isinstance(value, (list, ArrayValue)):
        return [tree(item) for item in value]          # ArrayValue: .value of each item (0 without bits)
    if isinstance(value, float):
        return "float", struct.pack("<d", value)
    return type(value).__name__, value


def feed_all(reassembler, frames):
    out = [t for t in (reassembler.feed(f) for f in frames) if t is not None]
    assert len(out) <= 1
    return out[0] if out else None
