"""The speed paths (bench.canbus.messages for dronecan values, bench.canbus.compiled records) give what
stock dronecan gives, value for value and bit for bit."""
from __future__ import annotations

import random
import struct

import dronecan
import pytest
from dronecan import dsdl
from dronecan.transport import CompoundValue, PrimitiveValue
from hypothesis import given, settings
from hypothesis import strategies as st

from support.codec import tree

from bench.canbus import codec, compiled, messages
from bench.canbus.ids import DataTypeId

codec.register_vendor_types()
MESSAGE_TYPES = sorted(
    (dtype for (dtid, kind), dtype in dronecan.DATATYPES.items() if kind == codec.KIND_MESSAGE),
    key=lambda t: t.default_dtid,
)
F16 = dsdl.PrimitiveType(dsdl.PrimitiveType.KIND_FLOAT, 16, dsdl.PrimitiveType.CAST_MODE_SATURATED)


def _random_value(ftype, rnd: random.Random):
    if isinstance(ftype, dsdl.PrimitiveType):
        if ftype.kind == dsdl.PrimitiveType.KIND_BOOLEAN:
            return rnd.random() < 0.5
        if ftype.kind == dsdl.PrimitiveType.KIND_UNSIGNED_INT:
            return rnd.getrandbits(ftype.bitlen)
        if ftype.kind == dsdl.PrimitiveType.KIND_SIGNED_INT:
            return rnd.getrandbits(ftype.bitlen) - (1 << (ftype.bitlen - 1))
        return rnd.choice([rnd.uniform(-1e3, 1e3), rnd.uniform(-1e6, 1e6), 0.0, float("inf"), float("nan")])
    if isinstance(ftype, dsdl.ArrayType):
        size = ftype.max_size if ftype.mode == dsdl.ArrayType.MODE_STATIC else rnd.randint(0, min(ftype.max_size, 12))
        return [_random_value(ftype.value_type, rnd) for _ in range(size)]
    value = CompoundValue(ftype)
    fields = [f for f in ftype.fields if not isinstance(f.type, dsdl.VoidType)]
    if ftype.union and fields:
        fields = [rnd.choice(fields)]
    for field in fields:
        setattr(value, field.name, _random_value(field.type, rnd))
    return value


def _stock_unpack(dtype, data: bytes):
    payload = CompoundValue(dtype)
    try:
        payload._unpack(dronecan.transport.bits_from_bytes(data), True)
    except Exception as exc:
        return type(exc)
    return tree(payload)


def _fast_unpack(dtype, data: bytes):
    """What the fast Reassembler decodes: a record, or (a type with a union) a dronecan value."""
    try:
        if compiled.supports(dtype):
            return tree(compiled.unpack(dtype, data))
        return tree(codec.unpack_payload(messages.new_payload(dtype), data))
    except Exception as exc:
        return type(exc)


def test_float16_value_reads_every_bit_pattern_like_stock():
    stock, fast = PrimitiveValue(F16), PrimitiveValue(F16)
    fast.__class__ = messages.Float16Value
    for word in range(1 << 16):
        stock._bits = fast._bits = format(word, "016b")
        assert struct.pack("<d", fast.value) == struct.pack("<d", stock.value), hex(word)
    stock._bits = fast._bits = None
    assert fast.value is None and stock.value is None


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_float16_value_writes_like_stock(value):
    stock, fast = PrimitiveValue(F16), PrimitiveValue(F16)
    fast.__class__ = messages.Float16Value
    stock.value = value
    fast.value = value
    assert fast._bits == stock._bits
    with pytest.raises(ValueError):
        fast.value = None


def test_new_payloads_carry_fast_float16_fields():
    solution = messages.new_payload(codec.data_type(DataTypeId.AHRS_SOLUTION))
    assert type(solution._fields["orientation_xyzw"]._ArrayValue__items[0]) is messages.Float16Value
    status = messages.new_payload(codec.data_type(DataTypeId.ESC_STATUS))
    assert type(status._fields["voltage"]) is messages.Float16Value
    assert type(status._fields["rpm"]) is PrimitiveValue


@pytest.mark.parametrize("seed", range(4))
def test_pack_and_unpack_equal_stock_for_every_message_type(seed):
    rnd = random.Random(seed)
    for dtype in MESSAGE_TYPES:
        payload = _random_value(dtype, rnd)
        stock_bits = payload._pack(tao=True)
        data = bytes(dronecan.transport.bytes_from_bits(stock_bits + "0" * (-len(stock_bits) % 8)))
        assert codec.payload_bytes(payload) == data, dtype.full_name
        if compiled.supports(dtype):
            assert codec.payload_bytes(compiled.from_dronecan(payload)) == data, dtype.full_name
        assert _fast_unpack(dtype, data) == _stock_unpack(dtype, data), dtype.full_name
        for cut in {0, 1, len(data) // 2, max(0, len(data) - 1)}:        # truncated payloads fail alike
            assert _fast_unpack(dtype, data[:cut]) == _stock_unpack(dtype, data[:cut]), (dtype.full_name, cut)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(MESSAGE_TYPES), st.binary(max_size=64))
def test_unpack_of_arbitrary_bytes_equals_stock(dtype, data):
    assert _fast_unpack(dtype, data) == _stock_unpack(dtype, data)


def _stock_message(dtype, **fields):
    value = CompoundValue(dtype)
    for name, item in fields.items():
        setattr(value, name, item)
    return value


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(min_value=-20000, max_value=20000), max_size=20),
       st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), max_size=9))
def test_dynamic_primitive_arrays_fill_like_stock_setattr(cmd, covariance):
    raw = codec.data_type(DataTypeId.ESC_RAW_COMMAND)
    assert codec.payload_bytes(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=cmd)) == \
        codec.payload_bytes(_stock_message(raw, cmd=cmd))
    assert list(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=tuple(cmd)).cmd) == list(_stock_message(raw, cmd=cmd).cmd)
    ahrs = codec.data_type(DataTypeId.AHRS_SOLUTION)
    fast = codec.message(DataTypeId.AHRS_SOLUTION, orientation_covariance=covariance)
    stock = _stock_message(ahrs, orientation_covariance=covariance)
    assert codec.payload_bytes(fast) == codec.payload_bytes(stock)
    assert tree(fast.orientation_covariance) == tree(stock.orientation_covariance)      # NaN, inf, saturation alike
    assert tree(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=cmd).cmd) == tree(_stock_message(raw, cmd=cmd).cmd)


def test_dynamic_arrays_refuse_what_stock_refuses():
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[0] * 21)          # longer than int14[<=20]
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[0, None])


def _f16_reference(value: float) -> int:
    """libuavcan's float16 rounding on struct, step by step as dronecan.transport.f16_from_f32 does it."""
    f32, u32 = struct.Struct("=f"), struct.Struct("=I")
    (u,) = u32.unpack(f32.pack(value))
    sign = u & 0x80000000
    u ^= sign
    if u >= 255 << 23:
        return (0x7FFF if u > 255 << 23 else 0x7C00) | (sign >> 16)
    (u,) = u32.unpack(f32.pack(f32.unpack(u32.pack(u & 0xFFFFF000))[0] * f32.unpack(u32.pack(15 << 23))[0]))
    return ((min(u + 0x1000, 31 << 23) >> 13) & 0xFFFF) | (sign >> 16)


def test_float16_rounding_of_every_float32_class_equals_the_reference():
    # the rounding reads u & 0xFFFFF000 only: one float32 per class covers them all
    f32, u32 = struct.Struct("=f"), struct.Struct("=I")
    for u in range(0, 255 << 23, 0x1000):
        value = f32.unpack(u32.pack(u | 0x0FFF))[0]
        assert messages.f16_from_f32(value) == _f16_reference(value), hex(u)
    for u in range(0, 255 << 23, 0x1000 * 97):     # the sign bit is only copied
        value = -f32.unpack(u32.pack(u))[0]
        assert messages.f16_from_f32(value) == _f16_reference(value), hex(u)
    for u in range(0, 1 << 12, 7):   # the stock implementation itself, on a spread of the classes
        value = f32.unpack(u32.pack((u << 19) | 0x5A5))[0]
        assert messages.f16_from_f32(value) == dronecan.transport.f16_from_f32(value) == _f16_reference(value)


@settings(max_examples=150, deadline=None)
@given(st.integers(min_value=-(1 << 33), max_value=1 << 33), st.integers(min_value=-40000, max_value=40000),
       st.integers(min_value=-3, max_value=300), st.booleans())
def test_primitive_fields_set_like_stock_setattr(count, rpm, small, flag):
    cases = {DataTypeId.ESC_STATUS: dict(error_count=count, rpm=rpm, power_rating_pct=small, esc_index=small),
             DataTypeId.NODE_STATUS: dict(uptime_sec=count, health=small, mode=small, vendor_specific_status_code=rpm),
             DataTypeId.PILOT_SETPOINT: dict(gripper=small, armed=flag)}
    for dtid, fields in cases.items():
        fast, stock = codec.message(dtid, **fields), _stock_message(codec.data_type(dtid), **fields)
        assert codec.payload_bytes(fast) == codec.payload_bytes(stock)
        assert tree(fast) == tree(stock)                       # saturated, truncated, bools: read back alike


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True, width=32),
       st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=3, max_size=3))
def test_float_fields_set_like_stock_setattr(wide, single, vector):
    cases = {DataTypeId.ESC_STATUS: dict(voltage=wide, current=single, temperature=-wide),          # float16
             # float32, float16
             DataTypeId.STATIC_PRESSURE: dict(static_pressure=wide, static_pressure_variance=single),
             DataTypeId.AHRS_SOLUTION: dict(angular_velocity=vector, linear_acceleration=[single] * 3),
             DataTypeId.CONTROLLER_STATUS: dict(wrench=vector + [wide], thrust=[single, wide, 0.0, -single])}
    for dtid, fields in cases.items():
        fast, stock = codec.message(dtid, **fields), _stock_message(codec.data_type(dtid), **fields)
        assert tree(fast) == tree(stock), fields
        for tao in (True, False):
            assert codec.payload_bytes(fast, tao) == codec.payload_bytes(stock, tao)


@pytest.mark.parametrize("seed", range(3))
def test_values_of_arrays_equal_list_of_stock_arrays(seed):
    rnd = random.Random(seed)
    reassembler = codec.Reassembler()
    arrays = 0
    for dtype in MESSAGE_TYPES:
        payload = _random_value(dtype, rnd)
        frames = codec.encode(payload, source_node_id=5, transfer_id=1, priority=16)
        decoded = [t for t in map(reassembler.feed, frames) if t is not None][0].payload
        for name, field in payload._fields.items():
            if isinstance(field, messages.ArrayValue) and not isinstance(field._type.value_type, dsdl.CompoundType):
                want = [struct.pack("<d", x) if isinstance(x, float) else x for x in list(field)]
                for array in (field, getattr(decoded, name)):          # a dronecan array, a record's list
                    got = messages.values(array)
                    assert [struct.pack("<d", x) if isinstance(x, float) else x for x in got] == want, (
                        dtype.full_name, name)
                    assert got is not array
                arrays += 1
    assert arrays > 50
