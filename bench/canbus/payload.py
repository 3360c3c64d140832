"""Serialised DroneCAN payloads: dronecan values to bytes and back, as dronecan's ``_pack``/``_unpack``.

:func:`payload_bytes` and :func:`unpack_payload` give the bits dronecan
gives (the tail array optimisation on, as for classic CAN), and fail where it
fails, walking the value once and reading the bit string by position instead
of building and copying one string per level.  The tests prove them equal to
stock dronecan for every message type (tests/test_canbus_fastpath.py).
"""
from __future__ import annotations

import functools
from typing import Any

from dronecan import dsdl
from dronecan.transport import ArrayValue, CompoundValue, PrimitiveValue, array_len_bits_from_max_size, le_from_be_bits

from bench.canbus.messages import Float16Value, _item_factory, bits_from_bytes, bytes_from_bits


def payload_bytes(payload: CompoundValue, tao: bool = True) -> bytes:
    """The serialised payload: ``payload._pack(tao)``.  The tail array optimisation
    is on for classic CAN and off for CAN FD, as in dronecan.

    Same bits as dronecan's ``_pack`` (which also trims and pads arrays as it
    does), gathered in one list instead of one string per level.
    """
    out: list[str] = []
    _pack(payload, tao, out)
    return bytes_from_bits("".join(out))


def unpack_payload(payload: CompoundValue, data: bytes, tao: bool = True) -> CompoundValue:
    """Fill ``payload`` from serialised bytes: ``payload._unpack(bits_from_bytes(data), tao)``.

    Same values and the same failures (``ValueError``/``IndexError`` for
    malformed data) as dronecan, reading the bit string by position instead
    of copying its rest at every field.
    """
    bits = bits_from_bytes(data)
    _unpack(payload, bits, 0, tao)
    return payload


def _le_bits(bits: str, bitlen: int) -> str:
    """``dronecan.transport.le_from_be_bits`` for a value of exactly ``bitlen`` bits."""
    if bitlen <= 8:
        return bits
    if bitlen == 16:
        return bits[8:] + bits[:8]
    return "".join([bits[max(0, i - 8):i] for i in range(bitlen, 0, -8)])


def _be_bits(bits: str) -> str:
    """``dronecan.transport.be_from_le_bits`` for a string of exactly the value's length."""
    size = len(bits)
    if size <= 8:
        return bits
    if size == 16:
        return bits[8:] + bits[:8]
    return "".join([bits[i:i + 8] for i in range(0, size, 8)][::-1])


@functools.lru_cache(maxsize=None)
def _tao_items(array_type: dsdl.ArrayType) -> bool:
    """A dynamic array whose items are all >= 8 bits: with TAO it has no length prefix."""
    return array_type.value_type.get_min_bitlen() >= 8


def _pack(value: Any, tao: bool, out: list) -> None:
    cls = type(value)
    if cls is PrimitiveValue or cls is Float16Value:
        bits, bitlen = value._bits, value._type.bitlen
        if not bits:
            out.append("0" * bitlen)
        elif len(bits) == bitlen:
            out.append(_le_bits(bits, bitlen))
        else:
            out.append(le_from_be_bits(bits, bitlen))
    elif cls is CompoundValue:
        fields = value._fields
        if value._is_union:
            out.append(value._pack(tao))
            return
        last = len(fields) - 1
        for index, field in enumerate(fields.values()):
            _pack(field, tao and index == last, out)
    elif cls is ArrayValue:
        atype = value._type
        items = value._ArrayValue__items[:atype.max_size]   # as dronecan: constrain the length
        value._ArrayValue__items = items
        if atype.mode == dsdl.ArrayType.MODE_STATIC:
            while len(items) < atype.max_size:
                items.append(value.new_item())
        elif tao and _tao_items(atype):
            for item in items:
                _pack(item, False, out)
            return
        else:
            width = array_len_bits_from_max_size(atype.max_size)
            out.append(le_from_be_bits(format(len(items), f"0{width}b"), width))
        last = len(items) - 1
        for index, item in enumerate(items):
            _pack(item, tao and index == last, out)
    else:                                  # VoidValue, or anything unexpected: dronecan itself
        out.append(value._pack(tao))


def _unpack(value: Any, bits: str, pos: int, tao: bool) -> int:
    """Read ``value`` from ``bits`` at ``pos``; the position after it."""
    cls = type(value)
    if cls is PrimitiveValue or cls is Float16Value:
        bitlen = value._type.bitlen
        if len(bits) - pos < bitlen:
            raise ValueError(f"Not enough bits; need {bitlen} but got {max(0, len(bits) - pos)}")
        value._bits = _be_bits(bits[pos:pos + bitlen])
        return pos + bitlen
    if cls is CompoundValue:
        if value._is_union:
            rest = value._unpack(bits[pos:], tao)
            return len(bits) - len(rest)
        fields = value._fields
        last = len(fields) - 1
        for index, field in enumerate(fields.values()):
            pos = _unpack(field, bits, pos, tao and index == last)
        return pos
    if cls is ArrayValue:
        atype = value._type
        if atype.mode == dsdl.ArrayType.MODE_STATIC:
            items = value._ArrayValue__items
            last = atype.max_size - 1
            for index in range(atype.max_size):
                pos = _unpack(items[index], bits, pos, tao and index == last)
            return pos
        items = value._ArrayValue__items = []
        new_item = _item_factory(atype)
        if tao and _tao_items(atype):
            while len(bits) - pos >= 8:
                item = new_item()
                pos = _unpack(item, bits, pos, False)
                items.append(item)
            return len(bits)
        width = array_len_bits_from_max_size(atype.max_size)
        if len(bits) - pos < width:
            raise ValueError(f"Not enough bits; need {width} but got {max(0, len(bits) - pos)}")
        count = int(_be_bits(bits[pos:pos + width]), 2)
        pos += width
        for index in range(count):
            item = new_item()
            pos = _unpack(item, bits, pos, tao and index == count - 1)
            items.append(item)
        return pos
    rest = value._unpack(bits[pos:], tao)   # VoidValue, or anything unexpected: dronecan itself
    return len(bits) - len(rest)
