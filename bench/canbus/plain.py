"""Plain values: the casts of DroneCAN primitive values between Python numbers and their bits,
exactly as dronecan's ``PrimitiveValue`` does them, for the compiled records
(:mod:`bench.canbus.compiled`, :mod:`bench.canbus.payload`).

* :class:`Plain`: one primitive type's casts (the reference and slow path);
* float16 / float32 / float64 vectors on ``struct``, bit strings through ``int``.

The tests prove all of it equal to stock dronecan.
"""
from __future__ import annotations

import functools
import struct
from typing import Any, Callable

from dronecan import dsdl
from dronecan.transport import PrimitiveValue, f32_from_f16

from bench.canbus.messages import _F16, _U16, _cloner, _fast_float16

_SATURATED = dsdl.PrimitiveType.CAST_MODE_SATURATED


class Plain:
    """A primitive type's casts between plain Python values and its bits, exactly as a dronecan
    ``PrimitiveValue`` does them (float16 through :class:`Float16Value`, proven equal to stock).

    The reference and slow path of :mod:`bench.canbus.compiled`, whose generated code takes
    the common values (ints in range, bools) straight and the rest here.
    """

    def __init__(self, ptype: dsdl.PrimitiveType) -> None:
        self.type = ptype
        self._new = _cloner(_fast_float16(PrimitiveValue(ptype)))

    def cast(self, value: Any) -> bool | int | float:
        """``item.value = value; return item.value``: what stock dronecan gives back (raises as it does)."""
        item = self._new()
        item.value = value
        return item.value

    def word(self, value: Any) -> int:
        """The unsigned ``bitlen``-bit word dronecan sends for ``value``."""
        item = self._new()
        item.value = value
        return int(item._bits, 2)

    def value(self, word: int) -> bool | int | float:
        """``.value`` of an item holding ``word``."""
        item = self._new()
        item._bits = format(word, f"0{self.type.bitlen}b")
        return item.value


@functools.lru_cache(maxsize=None)
def vector(code: str, count: int) -> struct.Struct:
    """``struct.Struct`` of ``count`` little-endian items (``e``, ``f``, ``d``, ``H``, ``I``, ``Q``)."""
    return struct.Struct(f"<{count}{code}")


@functools.lru_cache(maxsize=None)
def _low_bits(count: int) -> int:
    """The low 12 mantissa bits of ``count`` little-endian float32 words, as one int."""
    return int.from_bytes(b"\xff\x0f\x00\x00" * count, "little")


def f16_value(word: int) -> float:
    """A float16 word as ``dronecan.transport.f32_from_f16`` reads it (:class:`Float16Value`)."""
    if word & 0x7C00 == 0x7C00 and word & 0x03FF:        # NaN
        return f32_from_f16(word)
    return _F16.unpack(_U16.pack(word))[0]


def f16_values(data: bytes) -> list[float]:
    """Little-endian float16 words read as :func:`f16_value` does, all at once."""
    return f16_decoder(len(data) // 2)(data)


def f16_bytes(values: Any, plain: Plain) -> bytes:
    """The little-endian float16 words dronecan sends for ``values`` (cast as ``plain``)."""
    return f16_encoder(plain, len(values))(values)


def float_bytes(values: Any, plain: Plain) -> bytes:
    """The little-endian float32/float64 words dronecan sends for ``values`` (cast as ``plain``)."""
    return float_encoder(plain, len(values))(values)


@functools.lru_cache(maxsize=None)
def f16_decoder(count: int) -> Callable[[bytes], list[float]]:
    """:func:`f16_values` of ``count`` words, its structs bound."""
    halves, words = vector("e", count), vector("H", count)

    def decode(data: bytes) -> list[float]:
        out = list(halves.unpack(data))
        total = sum(out)
        if total != total:                               # a NaN among them (or inf - inf)
            out = [f16_value(word) for word in words.unpack(data)]
        return out
    return decode


@functools.lru_cache(maxsize=None)
def f16_encoder(plain: Plain, count: int) -> Callable[[Any], bytes]:
    """:func:`f16_bytes` of ``count`` values, its structs bound.

    libuavcan rounds the float32 ``x`` to half at its bit 12, ignoring the 12 bits below;
    with those 12 bits set to ones, ``struct``'s round-to-nearest-even decides alike (a
    remainder with its low bits set is never a tie), subnormals included.  Values beyond
    the half range, NaN and inf go through ``plain``.  The tests prove it for every
    float32 class.
    """
    singles, halves, words = vector("f", count), vector("e", count), vector("H", count)
    ones, size, fast = _low_bits(count), 4 * count, plain.type.cast_mode == _SATURATED

    def encode(values: Any) -> bytes:
        total = sum(values)
        if fast and total - total == 0:                  # no NaN, no inf
            try:
                rounded = (int.from_bytes(singles.pack(*values), "little") | ones).to_bytes(size, "little")
                return halves.pack(*singles.unpack(rounded))
            except (OverflowError, struct.error):        # beyond 65504 (or a huge int): saturate below
                pass
        return words.pack(*[plain.word(value) for value in values])
    return encode


@functools.lru_cache(maxsize=None)
def float_encoder(plain: Plain, count: int) -> Callable[[Any], bytes]:
    """:func:`float_bytes` of ``count`` values, its structs bound."""
    wide = plain.type.bitlen == 64
    floats, words = vector("d" if wide else "f", count), vector("Q" if wide else "I", count)
    fast = plain.type.cast_mode == _SATURATED

    def encode(values: Any) -> bytes:
        total = sum(values)
        if fast and total - total == 0:                  # no NaN, no inf
            try:
                return floats.pack(*values)
            except (OverflowError, struct.error):        # beyond the float32 range: saturate below
                pass
        return words.pack(*[plain.word(value) for value in values])
    return encode


def bytes_from_bits(bits: str) -> bytes:
    """``dronecan.transport.bytes_from_bits`` (zero-padded to whole bytes), through ``int``."""
    if len(bits) & 7:
        bits += "0" * (8 - (len(bits) & 7))
    return int(bits, 2).to_bytes(len(bits) // 8, "big") if bits else b""


def bits_from_bytes(data: bytes) -> str:
    """``dronecan.transport.bits_from_bytes``, through ``int``."""
    return format(int.from_bytes(data, "big"), f"0{8 * len(data)}b") if data else ""
