"""Serialised DroneCAN payloads: bytes of records and of dronecan values, and the code that packs records.

:func:`payload_bytes` / :func:`pack` give the bytes dronecan's ``_pack(tao)``
gives (zero-padded to whole bytes), :func:`unpack_payload` fills a dronecan
value as its ``_unpack`` does.  The tail array optimisation (``tao``) is on
for classic CAN and off for CAN FD.

For the records of :mod:`bench.canbus.compiled`, :func:`add_serialisers`
generates per type ``_pack_tao``/``_pack_plain`` (a record and an int in,
the int with the record's bits shifted in) and ``_unpack_tao``/``_unpack_plain``
(the payload as one int and the number of bits still to read, in; a record and
the bits left, out), in DroneCAN's bit order (dronecan/transport.py):

* a field of L bits is its little-endian byte chunks, the last one holding
  the L % 8 most significant bits, each chunk most significant bit first;
* static arrays: the items; dynamic arrays: a length prefix of
  ceil(log2(max_size + 1)) bits, then the items, except a tail array (the last
  field of the last field ..., items of 8 bits or more, ``tao`` on): no prefix,
  items until fewer than 8 bits remain;
* with ``tao`` only the last field (the last item) of a compound (array) gets it.

Values are cast again on packing, so the bits are always those dronecan would send.
"""
from __future__ import annotations

from typing import Any, Callable

from dronecan import dsdl
from dronecan.transport import CompoundValue, array_len_bits_from_max_size

from bench.canbus.messages import (
    f16_from_f32,
)
from bench.canbus.plain import (
    Plain,
    bits_from_bytes,
    bytes_from_bits,
    f16_bytes,
    f16_decoder,
    f16_encoder,
    f16_value,
    f16_values,
    float_bytes,
    float_encoder,
    vector,
)

_STATIC = dsdl.ArrayType.MODE_STATIC
_BOOL, _UINT, _SINT, _FLOAT = (dsdl.PrimitiveType.KIND_BOOLEAN, dsdl.PrimitiveType.KIND_UNSIGNED_INT,
                               dsdl.PrimitiveType.KIND_SIGNED_INT, dsdl.PrimitiveType.KIND_FLOAT)
_F32 = vector("f", 1)


def payload_bytes(payload: Any, tao: bool = True) -> bytes:
    """The serialised payload of a record or a dronecan value (``_pack(tao)``, padded to whole bytes)."""
    if isinstance(payload, CompoundValue):
        return bytes_from_bits(payload._pack(tao))
    return pack(payload, tao)


def pack(record: Any, tao: bool = True) -> bytes:
    """The serialised payload of a record of :mod:`bench.canbus.compiled`."""
    acc = record._pack_tao(1) if tao else record._pack_plain(1)      # a leading 1 bit keeps the length
    size = acc.bit_length() - 1
    pad = -size & 7
    return (acc << pad).to_bytes((size + pad >> 3) + 1, "big")[1:]


def unpack_payload(payload: CompoundValue, data: bytes, tao: bool = True) -> CompoundValue:
    """Fill a dronecan value from serialised bytes: ``payload._unpack(bits, tao)``
    (ValueError/IndexError for malformed data, as dronecan)."""
    payload._unpack(bits_from_bytes(data), tao)
    return payload


def add_serialisers(src: Any, fields: list, record_class: Callable[[dsdl.CompoundType], type]) -> None:
    """Append a type's ``_pack_*`` and ``_unpack_*`` functions (with and without ``tao``) to ``src``.

    ``src`` has ``add(depth, *lines)`` and ``ref(obj) -> name``; the functions use
    ``_new``, ``_cls``, ``_short`` and ``_from_bytes`` from its namespace.
    ``record_class`` gives the classes of nested compound types.
    """
    kinds = [(field.name, _KINDS[field.type.category](field.type, record_class)) for field in fields]
    last = len(kinds) - 1
    for tao in (True, False):
        suffix = "tao" if tao else "plain"
        src.add(0, f"def _pack_{suffix}(r, acc):")
        for index, (name, kind) in enumerate(kinds):
            kind.pack(src, f"r.{name}", tao and index == last, 1)
        src.add(1, "return acc")
        src.add(0, f"def _unpack_{suffix}(big, rem):", "    r = _new(_cls)")
        for index, (name, kind) in enumerate(kinds):
            kind.unpack(src, f"r.{name}", tao and index == last, 1)
        src.add(1, "return r, rem")


def int_range(ptype: dsdl.PrimitiveType) -> tuple[int, int]:
    """The ints a field of ``ptype`` holds unchanged (in both cast modes)."""
    if ptype.kind == _SINT:
        return -(1 << (ptype.bitlen - 1)), (1 << (ptype.bitlen - 1)) - 1
    return 0, (1 << ptype.bitlen) - 1


def zero(ptype: dsdl.PrimitiveType) -> bool | int | float:
    """The default value of a field of ``ptype`` (its bits all zero)."""
    return {_BOOL: False, _FLOAT: 0.0}.get(ptype.kind, 0)


def cast_expr(src: Any, ptype: dsdl.PrimitiveType, v: str) -> str:
    """Python expression: the name ``v`` cast as dronecan's setter and getter would give it back.

    Ints in range and bools pass as they are, floats in range take their fast
    conversion (the same in both cast modes); anything else goes through
    :class:`~bench.canbus.plain.Plain`.
    """
    slow = src.ref(Plain(ptype).cast)
    if ptype.kind == _BOOL:
        return f"{v} if {v}.__class__ is bool else {slow}({v})"
    if ptype.kind != _FLOAT:
        low, high = int_range(ptype)
        return f"{v} if {v}.__class__ is int and {low} <= {v} <= {high} else {slow}({v})"
    low, high = (repr(x) for x in ptype.value_range)
    if ptype.bitlen == 16:
        fast = f"{src.ref(f16_value)}({src.ref(f16_from_f32)}({v}))"
    elif ptype.bitlen == 32:
        fast = f"{src.ref(_F32.unpack)}({src.ref(_F32.pack)}({v}))[0]"
    else:
        fast = f"float({v})"
    return f"{fast} if {low} <= {v} <= {high} else {slow}({v})"


def fitter(size: int, default: Callable[[], Any]) -> Callable[[list], list]:
    """A static array's items as ``_pack`` takes them: trimmed or padded to ``size``."""
    def fit(items: list) -> list:
        items = list(items[:size])
        return items + [default() for _ in range(size - len(items))]
    return fit


# ---------------------------------------------------------------------- bit order
def _emit(bits: int, u: str) -> str:
    """DroneCAN's bit order of the ``bits``-bit unsigned ``u``: its little-endian byte chunks."""
    whole, rest = divmod(bits, 8)
    if bits <= 8:
        return u
    if whole == 2 and not rest:
        return f"(({u} & 255) << 8 | {u} >> 8)"
    if not rest:
        return f"_from_bytes({u}.to_bytes({whole}, 'little'), 'big')"
    low = (f"({u} & 255)" if whole == 1
           else f"_from_bytes(({u} & {(1 << 8 * whole) - 1}).to_bytes({whole}, 'little'), 'big')")
    return f"({low} << {rest} | {u} >> {8 * whole})"


def _absorb(bits: int, raw: str) -> str:
    """The unsigned value of ``bits`` bits read in DroneCAN's bit order (``_emit`` undone)."""
    whole, rest = divmod(bits, 8)
    if bits <= 8:
        return raw
    if whole == 2 and not rest:
        return f"(({raw} & 255) << 8 | {raw} >> 8)"
    if not rest:
        return f"_from_bytes({raw}.to_bytes({whole}, 'big'), 'little')"
    low = f"({raw} >> {rest})" if whole == 1 else f"_from_bytes(({raw} >> {rest}).to_bytes({whole}, 'big'), 'little')"
    return f"({low} | ({raw} & {(1 << rest) - 1}) << {8 * whole})"


def _take(src: Any, depth: int, bits: int | str, into: str = "R") -> None:
    """Lines reading the next ``bits`` (a number or a name) into ``into``; ValueError when short."""
    mask = (1 << bits) - 1 if isinstance(bits, int) else f"((1 << {bits}) - 1)"
    src.add(depth, f"if rem < {bits}:", f"    _short({bits}, rem)", f"rem -= {bits}", f"{into} = big >> rem & {mask}")


# ---------------------------------------------------------------------- field kinds
class _Void:
    def __init__(self, vtype: dsdl.VoidType, record_class: Callable) -> None:
        self.bits = vtype.bitlen

    def pack(self, src: Any, value: str, tao: bool, depth: int) -> None:
        src.add(depth, f"acc <<= {self.bits}")

    def unpack(self, src: Any, target: str, tao: bool, depth: int) -> None:
        src.add(depth, f"rem -= {self.bits}")          # dronecan: no check (a short stream just ends)


class _Scalar:
    def __init__(self, ptype: dsdl.PrimitiveType, record_class: Callable | None = None) -> None:
        self.type, self.bits = ptype, ptype.bitlen

    def pack_v(self, src: Any, depth: int) -> None:
        """Lines shifting the value ``v`` into ``acc``."""
        t, bits = self.type, self.bits
        if t.kind == _FLOAT:
            src.add(depth, f"acc = acc << {bits} | {src.ref(_float_emitter(Plain(t)))}(v)")
            return
        src.add(depth, f"v = {cast_expr(src, t, 'v')}")
        if t.kind == _SINT:
            src.add(depth, f"v &= {(1 << bits) - 1}")
        src.add(depth, f"acc = acc << {bits} | {_emit(bits, 'v')}")

    def pack(self, src: Any, value: str, tao: bool, depth: int) -> None:
        src.add(depth, f"v = {value}")
        self.pack_v(src, depth)

    def unpack(self, src: Any, target: str, tao: bool, depth: int) -> None:
        t, bits = self.type, self.bits
        _take(src, depth, bits)
        if t.kind == _BOOL:
            src.add(depth, f"{target} = R == 1")
        elif t.kind == _UINT:
            src.add(depth, f"{target} = {_absorb(bits, 'R')}")
        elif t.kind == _SINT:
            src.add(depth, f"u = {_absorb(bits, 'R')}", f"{target} = u - (u >> {bits - 1} << {bits})")
        elif bits == 16:
            src.add(depth, f"{target} = {src.ref(f16_value)}((R & 255) << 8 | R >> 8)")
        else:
            src.add(depth, f"{target} = {src.ref(vector('f' if bits == 32 else 'd', 1).unpack)}"
                           f"(R.to_bytes({bits // 8}, 'big'))[0]")


def _float_emitter(plain: Plain) -> Callable[[Any], int]:
    """The bits of a float field's value in DroneCAN's order (its little-endian bytes, read big-endian)."""
    ptype = plain.type
    (low, high), size = ptype.value_range, ptype.bitlen // 8        # in range, both cast modes agree
    if size == 2:
        def emit(value: Any) -> int:
            word = f16_from_f32(value) if low <= value <= high else plain.word(value)
            return (word & 255) << 8 | word >> 8
        return emit
    packer = vector("f" if size == 4 else "d", 1).pack

    def emit_wide(value: Any) -> int:
        if low <= value <= high:
            return int.from_bytes(packer(value), "big")
        return int.from_bytes(plain.word(value).to_bytes(size, "little"), "big")
    return emit_wide


class _Array:
    """What arrays share: length fitting on pack, the length prefix."""

    def __init__(self, atype: dsdl.ArrayType, record_class: Callable) -> None:
        self.type, self.size = atype, atype.max_size
        self.static = atype.mode == _STATIC
        self.tail = not self.static and atype.value_type.get_min_bitlen() >= 8   #: no prefix as a tail array
        self.width = 0 if self.static else array_len_bits_from_max_size(self.size)

    def pack_head(self, src: Any, value: str, tao: bool, depth: int, default: Callable[[], Any]) -> None:
        """``items`` trimmed (static: padded) as dronecan's ``_pack`` does, and the length prefix."""
        src.add(depth, f"items = {value}")
        if self.static:
            src.add(depth, f"if len(items) != {self.size}:",
                    f"    items = {src.ref(fitter(self.size, default))}(items)")
            return
        src.add(depth, f"if len(items) > {self.size}:", f"    items = items[:{self.size}]")
        if not (tao and self.tail):
            src.add(depth, "k = len(items)", f"acc = acc << {self.width} | {_emit(self.width, 'k')}")

    def take_count(self, src: Any, depth: int) -> None:
        _take(src, depth, self.width, "k")
        if self.width > 8:
            src.add(depth, f"k = {_absorb(self.width, 'k')}")


class _PrimitiveArray(_Array):
    def __init__(self, atype: dsdl.ArrayType, record_class: Callable) -> None:
        super().__init__(atype, record_class)
        self.item = _Scalar(atype.value_type)

    def pack(self, src: Any, value: str, tao: bool, depth: int) -> None:
        item = self.item
        nothing = zero(item.type)
        self.pack_head(src, value, tao, depth, lambda: nothing)
        if item.type.kind == _FLOAT and self.static:
            encoder = (f16_encoder if item.bits == 16 else float_encoder)(Plain(item.type), self.size)
            src.add(depth, f"acc = acc << {item.bits * self.size} | _from_bytes({src.ref(encoder)}(items), 'big')")
            return
        if item.type.kind == _FLOAT:
            convert = src.ref(f16_bytes if item.bits == 16 else float_bytes)
            src.add(depth, "if items:", f"    acc = acc << {item.bits} * len(items) | "
                                        f"_from_bytes({convert}(items, {src.ref(Plain(item.type))}), 'big')")
            return
        src.add(depth, "for v in items:")
        item.pack_v(src, depth + 1)

    def unpack(self, src: Any, target: str, tao: bool, depth: int) -> None:
        bits = self.item.bits
        if self.static:
            _take(src, depth, self.size * bits)
            self.decode(src, target, str(self.size), depth)
        elif tao and self.tail:            # the rest of the payload, whole items: dronecan reads while 8 bits remain
            src.add(depth, "if rem < 0:", "    rem = 0", f"k = rem // {bits}", f"rem -= k * {bits}",
                    "if rem >= 8:", f"    _short({bits}, rem)", f"R = big >> rem & ((1 << k * {bits}) - 1)")
            self.decode(src, target, "k", depth)
            src.add(depth, "rem = 0")
        else:
            self.take_count(src, depth)
            src.add(depth, f"need = k * {bits}")
            _take(src, depth, "need")
            self.decode(src, target, "k", depth)

    def decode(self, src: Any, target: str, count: str, depth: int) -> None:
        """Lines setting ``target`` to the ``count`` items held in ``R``."""
        t, bits = self.item.type, self.item.bits
        if t.kind == _FLOAT and bits == 16 and self.static:
            src.add(depth, f"{target} = {src.ref(f16_decoder(self.size))}(R.to_bytes({2 * self.size}, 'big'))")
        elif t.kind == _FLOAT and bits == 16:
            src.add(depth, f"{target} = {src.ref(f16_values)}(R.to_bytes(2 * k, 'big')) if k else []")
        elif t.kind == _FLOAT:
            code, size = ("f", 4) if bits == 32 else ("d", 8)
            src.add(depth, f"{target} = list({src.ref(vector)}({code!r}, {count})"
                           f".unpack(R.to_bytes({size} * {count}, 'big')))")
        elif t.kind == _UINT and bits == 8:
            src.add(depth, f"{target} = list(R.to_bytes({count}, 'big'))")
        elif t.kind == _BOOL:
            src.add(depth, f"{target} = [R >> s & 1 == 1 for s in range({count} - 1, -1, -1)]")
        else:                           # one pass: each item's bits (x), its value (u), sign-extended
            loops = f"for s in range(({count} - 1) * {bits}, -1, -{bits}) for x in [R >> s & {(1 << bits) - 1}]"
            if t.kind == _SINT:
                src.add(depth, f"{target} = [u - (u >> {bits - 1} << {bits}) {loops} for u in [{_absorb(bits, 'x')}]]")
            else:
                src.add(depth, f"{target} = [{_absorb(bits, 'x')} {loops}]")


class _Compound:
    """A nested compound field: a record of its own class (anything else is cast to one first)."""

    def __init__(self, ctype: dsdl.CompoundType, record_class: Callable) -> None:
        self.cls = record_class(ctype)

    def pack(self, src: Any, value: str, tao: bool, depth: int) -> None:
        cls = src.ref(self.cls)
        src.add(depth, f"x = {value}", f"if x.__class__ is not {cls}:", f"    x = {cls}._cast(x)",
                f"acc = x._pack_{'tao' if tao else 'plain'}(acc)")

    def unpack(self, src: Any, target: str, tao: bool, depth: int) -> None:
        src.add(depth, f"{target}, rem = {src.ref(self.cls)}._unpack_{'tao' if tao else 'plain'}(big, rem)")


class _CompoundArray(_Array):
    def __init__(self, atype: dsdl.ArrayType, record_class: Callable) -> None:
        super().__init__(atype, record_class)
        self.cls = record_class(atype.value_type)

    def pack(self, src: Any, value: str, tao: bool, depth: int) -> None:
        self.pack_head(src, value, tao, depth, self.cls)
        cls = src.ref(self.cls)
        last = tao and not self.tail                  # the last item takes the tail optimisation
        src.add(depth, "last = len(items) - 1" if last else "last = -1", "for i, x in enumerate(items):",
                f"    if x.__class__ is not {cls}:", f"        x = {cls}._cast(x)",
                "    acc = x._pack_tao(acc) if i == last else x._pack_plain(acc)")

    def unpack(self, src: Any, target: str, tao: bool, depth: int) -> None:
        cls = src.ref(self.cls)
        if self.static or not (tao and self.tail):
            if self.static:
                src.add(depth, f"k = {self.size}")
            else:
                self.take_count(src, depth)
            src.add(depth, "items = []", "for i in range(k):",
                    f"    x, rem = ({cls}._unpack_tao if i == {'k - 1' if tao else '-1'} "
                    f"else {cls}._unpack_plain)(big, rem)",
                    "    items.append(x)")
        else:                           # a tail array: items until fewer than 8 bits remain
            src.add(depth, "items = []", "while rem >= 8:", f"    x, rem = {cls}._unpack_plain(big, rem)",
                    "    items.append(x)", "rem = 0")
        src.add(depth, f"{target} = items")


def _array_kind(atype: dsdl.ArrayType, record_class: Callable) -> _Array:
    compound = atype.value_type.category == dsdl.Type.CATEGORY_COMPOUND
    return (_CompoundArray if compound else _PrimitiveArray)(atype, record_class)


#: The field kind of each DSDL category.
_KINDS: dict[int, Callable[..., Any]] = {
    dsdl.Type.CATEGORY_VOID: _Void, dsdl.Type.CATEGORY_PRIMITIVE: _Scalar,
    dsdl.Type.CATEGORY_COMPOUND: _Compound, dsdl.Type.CATEGORY_ARRAY: _array_kind,
}
