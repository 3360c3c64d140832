"""Compiled records: values and bits equal to stock dronecan for every message type, tail array
optimisation on (classic CAN) and off (CAN FD)."""
from __future__ import annotations

import random
import struct

import dronecan
import pytest
from dronecan import dsdl
from dronecan.transport import CompoundValue, bits_from_bytes, bytes_from_bits, get_dronecan_data_type
from hypothesis import given, settings
from hypothesis import strategies as st
from support.codec import MESSAGE_TYPES, SERVICE_TYPES, feed_all, random_compound, random_field, tree

from bench.canbus import codec, compiled, messages, plain
from bench.canbus.ids import DataTypeId

SUPPORTED = [t for t in MESSAGE_TYPES if compiled.supports(t)]
TAO = pytest.mark.parametrize("tao", [True, False], ids=["tao", "fd"])
INF, NAN = float("inf"), float("nan")


# ---------------------------------------------------------------------- helpers
def type_fields(dtype, mode=None):
    fields = dtype.fields if mode is None else getattr(dtype, f"{mode}_fields")
    return [f for f in fields if not isinstance(f.type, dsdl.VoidType)]


def stock_value(dtype, fields, mode=None):
    """A stock dronecan value with the given plain field values, set with setattr (as a user would)."""
    value = CompoundValue(dtype, _mode=mode)
    types = {f.name: f.type for f in type_fields(dtype, mode)}
    for name, item in fields.items():
        ftype = types[name]
        if isinstance(ftype, dsdl.CompoundType):
            item = stock_value(ftype, item)
        elif isinstance(ftype, dsdl.ArrayType) and isinstance(ftype.value_type, dsdl.CompoundType):
            item = [stock_value(ftype.value_type, x) for x in item]
        setattr(value, name, item)
    return value


def stock_bytes(value, tao):
    return bytes(bytes_from_bits(value._pack(tao)))


def outcome(build):
    """``tree(build())``, or the class of what it raised."""
    try:
        return tree(build())
    except Exception as exc:
        return type(exc)


def stock_unpack(dtype, data, tao, mode=None):
    def build():
        value = CompoundValue(dtype, _mode=mode)
        value._unpack(bits_from_bytes(data), tao)
        return value
    return outcome(build)


def fast_unpack(dtype, data, tao, mode=None):
    return outcome(lambda: compiled.unpack(dtype, data, tao, mode))


#: Values that stress the casts: saturation, truncation, float16 rounding ties, subnormals, NaN, inf.
WILD_FLOATS = [INF, -INF, NAN, -NAN, -0.0, 0.0, 65504.0, 65519.99, 65520.0, -65536.0, 1e39, -1e39, 3.4028235e38,
               1e-7, 6e-8, 3e-8, 2.0**-24 * 1.5, 2.0**-25, 2.0**-14, 1.0 + 2.0**-11, 1.0 + 3 * 2.0**-11,
               1.0 + 2.0**-11 - 2.0**-40, 1.0 + 2.0**-24, 10**40, -7, True]


def wild_primitive(ptype, rnd: random.Random):
    bits = ptype.bitlen
    if ptype.kind == dsdl.PrimitiveType.KIND_BOOLEAN:
        return rnd.choice([True, False, 0, 1, 2, -1])
    if ptype.kind == dsdl.PrimitiveType.KIND_FLOAT:
        return rnd.choice(WILD_FLOATS + [rnd.uniform(-1e5, 1e5), rnd.uniform(-1, 1), rnd.uniform(-7e-5, 7e-5),
                                         rnd.gauss(0, 1e-3),
                                         struct.unpack("<f", struct.pack("<I", rnd.getrandbits(32)))[0]])
    return rnd.choice([rnd.randint(-(1 << (bits + 1)), 1 << (bits + 1)), rnd.getrandbits(bits), 0, -1, 1 << bits,
                       (1 << bits) - 1, -(1 << (bits - 1)), -(1 << (bits - 1)) - 1, True, False])


def random_fields(dtype, rnd: random.Random, wild: bool, mode=None, depth=0) -> dict:
    """Plain field values (mappings for compounds); ``wild``: out of range, and over-long dynamic arrays."""
    out = {}
    for field in type_fields(dtype, mode):
        ftype = field.type
        if isinstance(ftype, dsdl.CompoundType):
            out[field.name] = random_fields(ftype, rnd, wild, depth=depth + 1)
        elif isinstance(ftype, dsdl.ArrayType):
            if ftype.mode == dsdl.ArrayType.MODE_STATIC:
                size = ftype.max_size
            else:
                size = rnd.randint(0, min(ftype.max_size, 12 if depth == 0 else 3))
                if wild and rnd.random() < 0.05:
                    size = ftype.max_size + 1                    # refused, by both
            item = ftype.value_type
            if isinstance(item, dsdl.CompoundType):
                out[field.name] = [random_fields(item, rnd, wild, depth=depth + 1) for _ in range(size)]
            else:
                out[field.name] = [(wild_primitive if wild else random_field)(item, rnd) for _ in range(size)]
        else:
            out[field.name] = (wild_primitive if wild else random_field)(ftype, rnd)
    return out


# ---------------------------------------------------------------------- construction and packing
def check_like_stock(dtype, fields, tao) -> bool:
    """Values after construction, packed bytes and unpacked values equal stock's; False if both refuse."""
    registered = dronecan.DATATYPES.get((dtype.default_dtid, dtype.kind)) is dtype
    build = (lambda: codec.message(dtype.default_dtid, **fields)) if registered else \
        (lambda: compiled.record_class(dtype)(**fields))
    stock = outcome(lambda: stock_value(dtype, fields))
    fast = outcome(build)
    assert fast == stock, dtype.full_name                               # same values, or the same exception
    if isinstance(stock, type):
        return False
    record, value = build(), stock_value(dtype, fields)
    assert isinstance(record, compiled.Record)
    data = compiled.pack(record, tao)
    assert data == stock_bytes(value, tao), dtype.full_name
    assert codec.payload_bytes(record, tao) == data
    assert fast_unpack(dtype, data, tao) == stock_unpack(dtype, data, tao) == tree(value), dtype.full_name
    for cut in sorted({0, 1, len(data) // 2, max(0, len(data) - 1)}):
        assert fast_unpack(dtype, data[:cut], tao) == stock_unpack(dtype, data[:cut], tao), (dtype.full_name, cut)
    return True


@TAO
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("wild", [False, True], ids=["in_range", "wild"])
def test_records_read_and_pack_like_stock_setattr_for_every_message_type(seed, wild, tao):
    rnd = random.Random(seed * 2 + wild)
    taken = sum(check_like_stock(dtype, random_fields(dtype, rnd, wild), tao) for dtype in SUPPORTED)
    assert taken > len(SUPPORTED) // 2


EDGE_TYPES = {
    "Inner": "int3 a\nuint8[<=5] tail\n",
    "Wide": "uint8 x\nuint8[<=2] y\n",
    "Edge": "bool flag\ntruncated int5 t\nsaturated uint12 u12\nint33 big\nvoid3\ntruncated float16 tf\n"
            "truncated float32 tf32\nfloat64[2] doubles\nfloat32[<=3] singles\nbool[<=7] bits\nint12[3] i12\n"
            "truncated float16[<=3] tf16s\ntruncated float32[2] tf32s\nInner[2] inners\nuint4[<=3] nib\n"
            "truncated uint63 u63\nInner[<=4] last\n",
    "EdgeStatic": "uint9 a\nInner[2] arr\n",              # a static compound array last: its last item takes tao
    "EdgeTail": "int2 a\nWide[<=3] wides\n",              # a tail array of compounds (items >= 8 bits)
    "EdgeVoid": "uint8 a\nvoid5\n",                      # a void last: a short payload still decodes
    "EdgeInts": "uint7 a\nint16[<=4] tail\n",
    "EdgeNested": "uint8 a\nEdgeStatic nested\n",        # tao down the last field of the last field
}


@pytest.fixture(scope="module")
def edge_types(tmp_path_factory):
    """Types no standard message has: odd widths, truncated floats, tao through nested compound arrays."""
    namespace = tmp_path_factory.mktemp("dsdl") / "edge"
    namespace.mkdir()
    for name, text in EDGE_TYPES.items():
        (namespace / f"{name}.uavcan").write_text(text)
    standard = str(messages.resources.files("dronecan") / "dsdl_specs" / "uavcan")
    return sorted(dsdl.parse_namespaces([str(namespace)], [standard]), key=lambda t: t.full_name)


@TAO
@pytest.mark.parametrize("seed", range(6))
def test_edge_types_read_pack_and_unpack_like_stock(edge_types, seed, tao):
    rnd = random.Random(seed)
    for dtype in edge_types:
        for wild in (False, True):
            for _ in range(5):
                check_like_stock(dtype, random_fields(dtype, rnd, wild), tao)
        for _ in range(20):
            data = bytes(rnd.getrandbits(8) for _ in range(rnd.randint(0, dtype.get_max_bitlen() // 8 + 2)))
            assert fast_unpack(dtype, data, tao) == stock_unpack(dtype, data, tao), (dtype.full_name, data.hex())


@TAO
def test_truncated_floats_just_beyond_their_range_become_infinite(edge_types, tao):
    edge = next(t for t in edge_types if t.full_name == "edge.Edge")
    fields = {"tf": 65519.99, "tf32": 3.4028235e38, "tf16s": [65519.99, 1.0], "tf32s": [3.4028235e38, -3.4028235e38]}
    assert check_like_stock(edge, fields, tao)
    record = compiled.record_class(edge)(**fields)
    assert (record.tf, record.tf16s, record.tf32s) == (INF, [INF, 1.0], [INF, -INF])


@TAO
@settings(max_examples=300, deadline=None)
@given(st.sampled_from(SUPPORTED), st.binary(max_size=80))
def test_unpack_of_arbitrary_bytes_equals_stock(tao, dtype, data):
    assert fast_unpack(dtype, data, tao) == stock_unpack(dtype, data, tao)


@TAO
@pytest.mark.parametrize("seed", range(3))
def test_unpack_of_cut_and_padded_payloads_equals_stock(seed, tao):
    rnd = random.Random(100 + seed)
    for dtype in SUPPORTED:
        data = stock_bytes(random_compound(dtype, rnd), tao)
        for cut in sorted({0, 1, len(data) // 2, max(0, len(data) - 1), len(data)}):
            assert fast_unpack(dtype, data[:cut], tao) == stock_unpack(dtype, data[:cut], tao), (dtype.full_name, cut)
        padded = data + bytes([rnd.getrandbits(8) for _ in range(3)])         # extra bytes (tail arrays read them)
        assert fast_unpack(dtype, padded, tao) == stock_unpack(dtype, padded, tao), dtype.full_name


@TAO
@pytest.mark.parametrize("request_not_response", [True, False], ids=["request", "response"])
def test_service_records_pack_and_unpack_like_stock(request_not_response, tao):
    rnd = random.Random(7)
    mode = "request" if request_not_response else "response"
    compiled_services = 0
    for dtype in SERVICE_TYPES:
        if not compiled.supports(dtype, mode):
            assert dtype.full_name == "uavcan.protocol.param.GetSet"     # param.Value is a union
            continue
        compiled_services += 1
        value = random_compound(dtype, rnd, mode)
        data = stock_bytes(value, tao)
        record = compiled.from_dronecan(value)
        assert record._mode == mode and get_dronecan_data_type(record) is dtype
        assert compiled.pack(record, tao) == data, dtype.full_name
        assert fast_unpack(dtype, data, tao, mode) == stock_unpack(dtype, data, tao, mode) == tree(value)
        assert tree(compiled.to_dronecan(record)) == tree(value)
    assert compiled_services == len(SERVICE_TYPES) - 1


def test_unions_are_not_compiled_and_stay_dronecan_values():
    unsupported = [t.full_name for t in MESSAGE_TYPES if not compiled.supports(t)]
    assert unsupported == ["uavcan.protocol.enumeration.Indication"]
    indication = dronecan.TYPENAMES["uavcan.protocol.enumeration.Indication"]
    with pytest.raises(ValueError, match="Indication: not compiled"):
        compiled.record_class(indication)
    payload = codec.message(indication.default_dtid)
    assert isinstance(payload, CompoundValue)
    frames = codec.encode(payload, source_node_id=5, transfer_id=0, priority=16)
    got = feed_all(codec.Reassembler(), frames)
    assert isinstance(got.payload, CompoundValue) and repr(got.payload) == repr(payload)
    assert not compiled.supports(codec.data_type(DataTypeId.NODE_STATUS), "request")   # a message has no mode


# ---------------------------------------------------------------------- the record classes
def test_records_of_every_type_default_like_a_fresh_stock_value():
    for dtype in SUPPORTED:
        cls = compiled.record_class(dtype)
        a, b = cls(), cls()
        assert tree(a) == tree(CompoundValue(dtype)), dtype.full_name
        assert a == b and a is not b
        assert compiled.pack(a) == stock_bytes(CompoundValue(dtype), True)
        for name, ftype in cls._fields.items():
            if isinstance(ftype, dsdl.ArrayType) and ftype.mode == dsdl.ArrayType.MODE_STATIC:
                assert len(getattr(a, name)) == ftype.max_size
            if isinstance(getattr(a, name), (list, compiled.Record)):
                assert getattr(a, name) is not getattr(b, name)       # nothing shared between records
        assert tree(compiled.from_dronecan(CompoundValue(dtype))) == tree(a)


def test_record_api():
    solution = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 7}, orientation_xyzw=[0, 0, 0, 1])
    cls = type(solution)
    assert get_dronecan_data_type(solution) is codec.data_type(DataTypeId.AHRS_SOLUTION) and cls._mode is None
    assert cls.__slots__ == ("timestamp", "orientation_xyzw", "orientation_covariance", "angular_velocity",
                             "angular_velocity_covariance", "linear_acceleration", "linear_acceleration_covariance")
    assert not hasattr(solution, "__dict__")
    assert repr(solution).startswith("uavcan.equipment.ahrs.Solution(timestamp=uavcan.Timestamp(usec=7), "
                                     "orientation_xyzw=[0.0, 0.0, 0.0, 1.0], orientation_covariance=[]")
    assert solution == codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 7}, orientation_xyzw=[0, 0, 0, 1.0])
    assert solution != codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 8})
    assert type(solution.orientation_xyzw[3]) is float and type(solution.timestamp.usec) is int
    status = codec.message(DataTypeId.NODE_STATUS)
    assert status.HEALTH_CRITICAL == 3 and type(status).MODE_OFFLINE == 7        # DSDL constants
    with pytest.raises(AttributeError):
        status.HEALTH_OK = 1
    with pytest.raises(ValueError, match=r"uavcan.protocol.NodeStatus has no field 'helth'; its fields are "
                                         r"uptime_sec, health, mode, sub_mode, vendor_specific_status_code"):
        codec.message(DataTypeId.NODE_STATUS, helth=1)
    with pytest.raises(ValueError, match="uavcan.Timestamp has no field 'sec'"):
        codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"sec": 1})
    assert codec.values(solution.orientation_xyzw) == [0.0, 0.0, 0.0, 1.0]
    assert codec.values(solution.orientation_xyzw) is not solution.orientation_xyzw
    command = codec.message(DataTypeId.ACTUATOR_ARRAY_COMMAND,
                            commands=[{"actuator_id": 3, "command_value": 0.5}, {"actuator_id": 4}])
    assert [(c.actuator_id, c.command_value) for c in command.commands] == [(3, 0.5), (4, 0.0)]


def test_nested_values_given_as_records_or_dronecan_values_are_copied_and_cast():
    stamp = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 5}).timestamp
    solution = codec.message(DataTypeId.AHRS_SOLUTION, timestamp=stamp)
    assert solution.timestamp == stamp and solution.timestamp is not stamp
    stock_stamp = CompoundValue(dronecan.TYPENAMES["uavcan.Timestamp"], usec=9)
    assert codec.message(DataTypeId.AHRS_SOLUTION, timestamp=stock_stamp).timestamp.usec == 9
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.AHRS_SOLUTION, timestamp=42)
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.ACTUATOR_ARRAY_COMMAND, commands=[1, 2])


def test_attributes_set_later_are_kept_as_given_and_packed_as_dronecan_casts_them():
    raw = codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[1, 2])
    raw.cmd = list(range(-9000, 9000, 700))                 # 26 items, beyond int14: trimmed, saturated on pack
    assert len(raw.cmd) == 26
    stock = CompoundValue(raw._type, cmd=raw.cmd[:20])
    assert compiled.pack(raw) == compiled.pack(raw, tao=True) == stock_bytes(stock, True)
    assert compiled.pack(raw, False) == stock_bytes(stock, False)
    solution = codec.message(DataTypeId.AHRS_SOLUTION)
    solution.timestamp.usec = (1 << 60) + 5                 # uint56, truncated
    solution.orientation_xyzw = (1, 2.0, 1e9)               # short static array: padded; saturated
    solution.angular_velocity[1] = NAN
    solution.linear_acceleration_covariance = [70000.0, -INF]
    assert solution.timestamp.usec == (1 << 60) + 5 and solution.orientation_xyzw == (1, 2.0, 1e9)
    stock = stock_value(solution._type, {"timestamp": {"usec": (1 << 60) + 5}, "orientation_xyzw": [1, 2.0, 1e9],
                                         "angular_velocity": [0.0, NAN, 0.0],
                                         "linear_acceleration_covariance": [70000.0, -INF]})
    for tao in (True, False):
        assert compiled.pack(solution, tao) == stock_bytes(stock, tao)
    status = codec.message(DataTypeId.ESC_STATUS)
    status.voltage, status.rpm, status.error_count, status.esc_index = 1e6, -(1 << 20), -3, True
    stock = CompoundValue(status._type, voltage=1e6, rpm=-(1 << 20), error_count=-3, esc_index=True)
    assert compiled.pack(status) == stock_bytes(stock, True)


def test_short_static_arrays_are_padded_at_construction():
    solution = codec.message(DataTypeId.AHRS_SOLUTION, orientation_xyzw=[0.5, 0.25])
    assert solution.orientation_xyzw == [0.5, 0.25, 0.0, 0.0]          # stock reads [0.5, 0.25] until it packs
    stock = CompoundValue(solution._type, orientation_xyzw=[0.5, 0.25])
    assert compiled.pack(solution) == stock_bytes(stock, True)
    assert list(stock.orientation_xyzw) == [0.5, 0.25, 0.0, 0.0]         # padded by _pack


def test_array_values_of_any_sequence_and_strings():
    raw_type = codec.data_type(DataTypeId.ESC_RAW_COMMAND)
    assert codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=(k for k in (1, 2, 3))).cmd == [1, 2, 3]
    numpy = pytest.importorskip("numpy")
    from_numpy = codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=numpy.array([5, -9000, 9000]))
    assert from_numpy.cmd == [5, -8192, 8191] and all(type(v) is int for v in from_numpy.cmd)
    assert compiled.pack(from_numpy) == stock_bytes(CompoundValue(raw_type, cmd=[5, -9000, 9000]), True)
    log_type = dronecan.TYPENAMES["uavcan.protocol.debug.LogMessage"]
    record = compiled.record_class(log_type)(source="bench", text="héllo")
    stock = CompoundValue(log_type, source="bench", text="héllo")
    assert tree(record) == tree(stock) and compiled.pack(record) == stock_bytes(stock, True)
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.ESC_RAW_COMMAND, cmd="abc")             # not a string-like array
    with pytest.raises(AttributeError):
        codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=5)


def test_to_and_from_dronecan_round_trip():
    rnd = random.Random(3)
    for dtype in SUPPORTED:
        value = random_compound(dtype, rnd)
        record = compiled.from_dronecan(value)
        assert tree(record) == tree(value)
        back = compiled.to_dronecan(record)
        assert isinstance(back, CompoundValue) and repr(back) == repr(value)
        assert tree(compiled.from_dronecan(back)) == tree(record)


# ---------------------------------------------------------------------- float16, every pattern
def test_float16_words_read_like_stock_all_at_once():
    stock = dronecan.transport.PrimitiveValue(dsdl.PrimitiveType(dsdl.PrimitiveType.KIND_FLOAT, 16, 0))
    data = struct.pack("<65536H", *range(1 << 16))
    got = plain.f16_values(data)
    want = []
    for word in range(1 << 16):
        stock._bits = format(word, "016b")
        want.append(stock.value)
    assert [struct.pack("<d", x) for x in got] == [struct.pack("<d", x) for x in want]
    assert [struct.pack("<d", plain.f16_value(w)) for w in range(0, 1 << 16, 37)] == \
        [struct.pack("<d", want[w]) for w in range(0, 1 << 16, 37)]


def test_float16_vector_rounding_equals_libuavcan_for_every_float32_class():
    """The rounding reads the float32 bits above bit 12: one value per class (with random low bits) covers them."""
    ptype = dsdl.PrimitiveType(dsdl.PrimitiveType.KIND_FLOAT, 16, dsdl.PrimitiveType.CAST_MODE_SATURATED)
    caster = plain.Plain(ptype)
    rnd = random.Random(5)
    count = 4096
    encode = plain.f16_encoder(caster, count)
    classes = list(range(0, 0x7F800000, 0x1000))
    for start in range(0, len(classes), count):
        chunk = classes[start:start + count]
        chunk += chunk[:count - len(chunk)]
        words = [u | rnd.getrandbits(12) for u in chunk]
        values = [(-1) ** (k & 1) * x
                  for k, x in enumerate(struct.unpack(f"<{count}f", struct.pack(f"<{count}I", *words)))]
        got = struct.unpack(f"<{count}H", encode(values))
        assert list(got) == [messages.f16_from_f32(min(max(v, -65504.0), 65504.0)) for v in values], hex(chunk[0])
    for value in WILD_FLOATS + [1e300, -1e300]:                          # through the stock implementation
        item = dronecan.transport.PrimitiveValue(ptype)
        item.value = value
        assert struct.unpack("<H", plain.f16_bytes([value, 0.5], caster)[:2])[0] == int(item._bits, 2), value
