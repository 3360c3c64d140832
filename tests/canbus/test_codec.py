"""The DroneCAN codec: every message type through frames and back, equal to stock dronecan."""
from __future__ import annotations

import random
import struct
from pathlib import Path

import can
import dronecan
import pytest
from dronecan import dsdl
from dronecan.transport import CompoundValue, Frame
from hypothesis import given, settings
from hypothesis import strategies as st
from support.codec import MESSAGE_TYPES, SERVICE_TYPES, feed_all, random_compound, tree

from bench.canbus import codec, compiled, ids, plain
from bench.canbus.ids import DataTypeId

codec.register_vendor_types()

def stock_frames(payload, source, tid, priority, fd=False):
    transfer = dronecan.transport.Transfer(
        transfer_id=tid, source_node_id=source, payload=payload, transfer_priority=priority, canfd=fd
    )
    return transfer.to_frames()


def stock_decode(frames):
    transfer = dronecan.transport.Transfer()
    transfer.from_frames([Frame(f.arbitration_id, f.data, canfd=f.is_fd) for f in frames])
    return transfer


# ---------------------------------------------------------------------- ids and types
def test_every_bench_id_matches_its_dsdl_definition():
    for dtid, name in ids.TYPE_NAMES.items():
        dtype = codec.data_type(dtid)
        assert dtype.full_name == name
        assert dtype.default_dtid == dtid
    assert set(ids.TYPE_NAMES) == set(DataTypeId)


def test_vendor_types_come_from_the_package_not_the_home_directory():
    files = sorted(p.name for p in codec.vendor_dsdl_dir().glob("*.uavcan"))
    assert files == [f"{int(DataTypeId.PILOT_SETPOINT)}.PilotSetpoint.uavcan",
                     f"{int(DataTypeId.CONTROLLER_STATUS)}.ControllerStatus.uavcan"]
    dtype = dronecan.TYPENAMES["udrobot.PilotSetpoint"]
    assert dronecan.DATATYPES[(int(DataTypeId.PILOT_SETPOINT), codec.KIND_MESSAGE)] is dtype
    assert dtype.base_crc == dsdl.crc16_from_bytes(struct.pack("<Q", dtype.get_data_type_signature()))
    codec.register_vendor_types()  # idempotent
    assert dronecan.TYPENAMES["udrobot.PilotSetpoint"] is dtype


def test_a_vendor_type_taking_a_used_id_is_refused(tmp_path: Path):
    namespace = tmp_path / "clash"
    namespace.mkdir()
    (namespace / "20000.Clash.uavcan").write_text("uint8 x\n")
    with pytest.raises(ValueError, match="20000 of clash.Clash is already used by ardupilot"):
        codec.register_vendor_types(namespace)
    assert "clash.Clash" not in dronecan.TYPENAMES


def test_message_builds_by_id_and_names_bad_fields():
    raw = codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[0, 8191, -8191, 100])
    assert list(raw.cmd) == [0, 8191, -8191, 100]
    sol = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 1234}, orientation_xyzw=[0, 0, 0, 1])
    assert sol.timestamp.usec == 1234 and list(sol.orientation_xyzw) == [0, 0, 0, 1]
    with pytest.raises(ValueError, match="RawCommand has no field 'cmdd'"):
        codec.message(DataTypeId.ESC_RAW_COMMAND, cmdd=[1])
    with pytest.raises(KeyError, match="data type id 4242"):
        codec.message(4242)


def test_new_payloads_are_independent_and_equal_to_stock_construction():
    for dtype in MESSAGE_TYPES:
        a, b = codec.new_payload(dtype), codec.new_payload(dtype)
        assert repr(a) == repr(CompoundValue(dtype))
        assert codec.payload_bytes(a) == bytes(dronecan.transport.Transfer(payload=CompoundValue(dtype),
                                                                           source_node_id=1).payload or b"")
    a = codec.message(DataTypeId.AHRS_SOLUTION)
    b = codec.message(DataTypeId.AHRS_SOLUTION)
    a.angular_velocity[0] = 1.0
    a.timestamp.usec = 5
    assert b.angular_velocity[0] == 0.0 and b.timestamp.usec == 0


# ---------------------------------------------------------------------- round trips
@pytest.mark.parametrize("fd", [False, True], ids=["classic", "fd"])
@pytest.mark.parametrize("seed", range(3))
def test_every_message_type_round_trips_and_matches_stock_dronecan(seed, fd):
    rnd = random.Random(seed)
    fast, stock = codec.Reassembler(), codec.Reassembler(stock=True)
    multi_frame = 0
    for dtype in MESSAGE_TYPES:
        payload = random_compound(dtype, rnd)
        source, tid, prio = rnd.randint(1, 127), rnd.randint(0, 31), rnd.randint(0, 31)
        frames = codec.encode(payload, source_node_id=source, transfer_id=tid, priority=prio, fd=fd)
        expected = stock_frames(payload, source, tid, prio, fd)
        assert [(f.arbitration_id, bytes(f.data)) for f in frames] == [
            (f.message_id, bytes(f.bytes)) for f in expected
        ], dtype.full_name
        assert all(f.is_extended_id and f.is_fd == fd and len(f.data) in codec.FD_LENGTHS for f in frames)
        assert all(len(f.data) == (64 if fd else 8) for f in frames[:-1])       # only the last frame is short
        assert fd or all(len(f.data) <= 8 for f in frames)
        multi_frame += len(frames) > 1
        for reassembler in (fast, stock):
            got = feed_all(reassembler, frames)
            assert got is not None, (dtype.full_name, reassembler.errors)
            assert (got.data_type_id, got.source_node_id, got.transfer_id, got.priority) == (
                dtype.default_dtid, source, tid, prio)
            assert codec.payload_bytes(got.payload) == codec.payload_bytes(payload), dtype.full_name
            assert tree(got.payload) == tree(payload), dtype.full_name
        decoded = feed_all(fast, frames).payload                  # the fast path: records, where the type compiles
        assert isinstance(decoded, compiled.Record) == compiled.supports(dtype), dtype.full_name
        assert tree(stock_decode(frames).payload) == tree(decoded), dtype.full_name
    assert not fast.errors and not stock.errors
    assert multi_frame >= 3                      # multi-frame transfers (CRC, toggles) are covered too


def test_fd_frames_pad_to_valid_lengths_like_dronecan():
    """As dronecan pads, except where it leaves a 63-byte last frame (no DLC has 63 bytes): one more byte."""
    mended = []
    for size in range(1, 260):
        payload = bytes(range(size))[:size] if size < 256 else bytes(size)
        frames = codec.frame_data(payload, 0xFFFF, 7, fd=True)
        transfer = dronecan.transport.Transfer(transfer_id=7, source_node_id=1, canfd=True)
        transfer.payload, transfer.data_type_id, transfer.data_type_crc = payload, 1, 0xFFFF
        stock = [bytes(f.bytes) for f in transfer.to_frames()]
        assert all(len(f) in codec.FD_LENGTHS for f in frames), size
        if all(len(f) in codec.FD_LENGTHS for f in stock):
            assert frames == stock, size
        else:
            mended.append(size)
            assert len(frames) == len(stock) and len(frames[-1]) == 64 and len(stock[-1]) == 63
            crc_bytes = 2 if len(frames) > 1 else 0
            data = b"".join(f[:-1] for f in frames)[crc_bytes:]
            assert data == payload + bytes(len(data) - size)                  # zero padding only
    assert mended == [62, 123, 186, 249]


def test_a_short_non_final_fd_frame_is_counted_as_truncated():
    payload = codec.message(DataTypeId.AHRS_SOLUTION, orientation_covariance=[1.0] * 9,
                            angular_velocity_covariance=[2.0] * 9, linear_acceleration_covariance=[3.0] * 9)
    frames = codec.encode(payload, source_node_id=40, transfer_id=1, priority=8, fd=True)
    assert len(frames) == 2 and len(frames[0].data) == 64
    reassembler = codec.Reassembler()
    assert feed_all(reassembler, frames) is not None
    short = can.Message(arbitration_id=frames[0].arbitration_id, is_extended_id=True, is_fd=True,
                        data=bytes(frames[0].data)[:31] + bytes(frames[0].data)[-1:])
    assert feed_all(reassembler, [short, frames[1]]) is None
    assert reassembler.errors["truncated"] == 1


@pytest.mark.parametrize("request_not_response", [True, False])
def test_service_transfers_decode_like_stock(request_not_response):
    rnd = random.Random(7)
    reassembler = codec.Reassembler()
    for dtype in SERVICE_TYPES:
        mode = "request" if request_not_response else "response"
        payload = random_compound(dtype, rnd, mode)
        transfer = dronecan.transport.Transfer(
            transfer_id=3, source_node_id=100, dest_node_id=21, payload=payload, transfer_priority=20,
            service_not_message=True, request_not_response=request_not_response,
        )
        frames = [can.Message(arbitration_id=f.message_id, data=f.bytes, is_extended_id=True)
                  for f in transfer.to_frames()]
        got = feed_all(reassembler, frames)
        assert got is not None, dtype.full_name
        assert (got.dest_node_id, got.request, got.source_node_id) == (21, request_not_response, 100)
        assert tree(got.payload) == tree(stock_decode(frames).payload), dtype.full_name
        assert isinstance(got.payload, compiled.Record) == compiled.supports(dtype, mode)
    assert not reassembler.errors


def test_bench_messages_round_trip_with_their_values():
    cases = {
        DataTypeId.ESC_RAW_COMMAND: dict(cmd=[8191, -8191, 0, 1234]),
        DataTypeId.ESC_STATUS: dict(error_count=3, voltage=16.0, current=12.5, temperature=293.25, rpm=-3200,
                                    power_rating_pct=50, esc_index=2),
        DataTypeId.HARDPOINT_COMMAND: dict(hardpoint_id=ids.GRIPPER_HARDPOINT_ID, command=ids.GRIPPER_GRIP),
        DataTypeId.HARDPOINT_STATUS: dict(hardpoint_id=0, payload_weight=4.5, payload_weight_variance=0.0625, status=1),
        DataTypeId.ACTUATOR_ARRAY_COMMAND: dict(commands=[{"actuator_id": 0, "command_type": 0, "command_value": 1.0}]),
        DataTypeId.AHRS_SOLUTION: dict(timestamp={"usec": 123_450_000}, orientation_xyzw=[0.0, 0.0, 0.5, 0.75],
                                       angular_velocity=[0.25, -0.5, 0.125], linear_acceleration=[0.0, 0.5, -9.8125]),
        DataTypeId.STATIC_PRESSURE: dict(static_pressure=111_111.0, static_pressure_variance=400.0),
        DataTypeId.NODE_STATUS: dict(uptime_sec=42, health=1, mode=0, vendor_specific_status_code=7),
        DataTypeId.PILOT_SETPOINT: dict(timestamp={"usec": 10_000}, depth=1.5, roll=0.25, pitch=-0.125, yaw=3.0,
                                        gripper=1, armed=True),
        DataTypeId.CONTROLLER_STATUS: dict(timestamp={"usec": 20_000}, wrench=[1.0, 0.5, 0.25, 0.125],
                                           thrust=[10.0, -10.0, 5.0, -5.0], saturation=1, mode=1),
    }
    assert set(cases) == set(DataTypeId)
    reassembler = codec.Reassembler()
    for tid, (dtid, fields) in enumerate(cases.items()):
        frames = codec.encode(codec.message(dtid, **fields), source_node_id=10, transfer_id=tid, priority=16)
        got = feed_all(reassembler, frames).payload
        for name, value in fields.items():
            decoded = getattr(got, name)
            if isinstance(value, dict):
                assert {k: getattr(decoded, k) for k in value} == value
            elif isinstance(value, list) and isinstance(value[0], dict):
                assert [{k: getattr(item, k) for k in value[0]} for item in decoded] == value
            elif isinstance(value, list):
                assert list(decoded) == pytest.approx(value, rel=1e-6)
            else:
                assert decoded == pytest.approx(value, rel=1e-6), name


# ---------------------------------------------------------------------- accelerations equal stock
@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True, width=32))
def test_float16_conversion_equals_stock(value):
    assert codec.f16_from_f32(value) == dronecan.transport.f16_from_f32(value)
    for cast_mode in (dsdl.PrimitiveType.CAST_MODE_SATURATED, dsdl.PrimitiveType.CAST_MODE_TRUNCATED):
        ptype = dsdl.PrimitiveType(dsdl.PrimitiveType.KIND_FLOAT, 16, cast_mode)
        stock_item, fast_item = dronecan.transport.PrimitiveValue(ptype), dronecan.transport.PrimitiveValue(ptype)
        stock_item.value = value
        codec.set_float16(fast_item, value)
        assert fast_item._bits == stock_item._bits


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300))
def test_bytes_and_bits_helpers_equal_stock(data):
    assert plain.bits_from_bytes(data) == dronecan.transport.bits_from_bytes(data)
    bits = dronecan.transport.bits_from_bytes(data)
    assert plain.bytes_from_bits(bits) == bytes(dronecan.transport.bytes_from_bits(bits))
    assert plain.bytes_from_bits(bits[:-3] if bits else bits) == bytes(
        dronecan.transport.bytes_from_bits(bits[:-3] if bits else bits))
    assert codec.transfer_crc(data, 0x1234) == dsdl.crc16_from_bytes(data, initial=0x1234)


def test_message_fast_paths_serialise_like_stock_setattr():
    rnd = random.Random(11)
    for _ in range(200):
        fields = {
            "timestamp": {"usec": rnd.getrandbits(40)},
            "orientation_xyzw": [rnd.uniform(-1, 1) for _ in range(4)],
            "angular_velocity": [rnd.uniform(-1e5, 1e5) for _ in range(3)],   # beyond float16: saturates
            "linear_acceleration": [rnd.gauss(0, 10) for _ in range(3)],
            "orientation_covariance": [rnd.uniform(0, 1) for _ in range(rnd.randint(0, 9))],
        }
        fast = codec.message(DataTypeId.AHRS_SOLUTION, **fields)
        dtype = codec.data_type(DataTypeId.AHRS_SOLUTION)
        stock = CompoundValue(dtype)
        for name, value in fields.items():
            if isinstance(value, dict):
                for key, item in value.items():
                    setattr(getattr(stock, name), key, item)
            else:
                setattr(stock, name, value)
        assert codec.payload_bytes(fast) == codec.payload_bytes(stock)
        voltage, current = rnd.uniform(0, 70000), rnd.gauss(0, 30)
        status = codec.message(DataTypeId.ESC_STATUS, voltage=voltage, current=current)
        stock_status = CompoundValue(codec.data_type(DataTypeId.ESC_STATUS), voltage=voltage, current=current)
        assert codec.payload_bytes(status) == codec.payload_bytes(stock_status), (voltage, current)
