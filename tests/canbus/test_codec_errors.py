"""Lost and malformed frames: dropped, counted, logged, never fatal."""
from __future__ import annotations

import logging

import can
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.canbus import codec
from bench.canbus.ids import DataTypeId, NodeId


def solution_frames(tid: int = 0) -> list[can.Message]:
    sol = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 10_000 + tid},
                        orientation_xyzw=[0, 0, 0, 1], angular_velocity=[0.1, 0.2, 0.3],
                        linear_acceleration=[0, 0, -9.81])
    frames = codec.encode(sol, source_node_id=NodeId.AHRS, transfer_id=tid, priority=8)
    assert len(frames) == 5
    return frames


def raw_frame(tid: int = 0) -> can.Message:
    (frame,) = codec.encode(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[1, 2, 3, 4]),
                            source_node_id=NodeId.CONTROLLER, transfer_id=tid, priority=8)
    return frame


def with_data(frame: can.Message, data: bytes) -> can.Message:
    return can.Message(arbitration_id=frame.arbitration_id, is_extended_id=True, data=data)


def feed(reassembler: codec.Reassembler, frames) -> list:
    return [t for t in (reassembler.feed(f) for f in frames) if t is not None]


def test_lost_middle_frame_drops_the_transfer_and_the_next_one_decodes():
    r = codec.Reassembler()
    frames = solution_frames(0)
    assert feed(r, frames[:2] + frames[3:]) == []
    assert r.errors == {"missing_frame": 1}
    (ok,) = feed(r, solution_frames(1))
    assert ok.payload.timestamp.usec == 10_001 and ok.transfer_id == 1


def test_two_lost_middle_frames_fail_the_crc():
    r = codec.Reassembler()
    frames = solution_frames(0)
    assert feed(r, frames[:1] + frames[3:]) == []
    assert r.errors == {"crc": 1}


def test_lost_last_frame_is_noticed_when_the_next_transfer_of_that_id_starts():
    r = codec.Reassembler()
    frames = solution_frames(4)
    assert feed(r, frames[:-1]) == []
    assert not r.errors  # still waiting
    (ok,) = feed(r, solution_frames(4))  # same transfer id again (after a wrap)
    assert ok.transfer_id == 4 and r.errors == {"missing_frame": 1}


def test_a_dropped_transfer_is_counted_once_even_without_its_last_frame():
    r = codec.Reassembler()
    frames = solution_frames(2)
    assert feed(r, frames[:2] + frames[3:4]) == []                     # frame 2 and the last frame lost
    (ok,) = feed(r, solution_frames(2))
    assert ok.transfer_id == 2 and r.errors == {"missing_frame": 1}


def test_lost_first_frame_counts_the_orphans():
    r = codec.Reassembler()
    assert feed(r, solution_frames(0)[1:]) == []
    assert r.errors == {"missing_frame": 4}


def test_bad_crc_is_counted():
    r = codec.Reassembler()
    frames = solution_frames()
    frames[2] = with_data(frames[2], bytes([frames[2].data[0] ^ 0x01]) + bytes(frames[2].data[1:]))
    assert feed(r, frames) == []
    assert r.errors == {"crc": 1}
    stock = codec.Reassembler(stock=True)
    assert feed(stock, frames) == [] and stock.errors == {"crc": 1}


def test_unknown_data_type_is_counted():
    r = codec.Reassembler()
    unknown = can.Message(arbitration_id=(16 << 24) | (12345 << 8) | 21, is_extended_id=True, data=b"\x01\x02\xc0")
    assert r.feed(unknown) is None
    assert r.errors == {"unknown_type": 1}


def test_truncated_frames_are_counted():
    r = codec.Reassembler()
    frames = solution_frames()
    assert r.feed(with_data(frames[0], b"")) is None                      # no tail byte at all
    short_middle = frames[:1] + [with_data(frames[1], bytes(frames[1].data[:4]) + bytes(frames[1].data[-1:]))]
    assert feed(r, short_middle + frames[2:]) == []                      # non-final frame shorter than 8 bytes
    status = codec.encode(codec.message(DataTypeId.NODE_STATUS, uptime_sec=5), source_node_id=21,
                          transfer_id=0, priority=24)[0]
    assert r.feed(with_data(status, bytes(status.data[:2]) + bytes(status.data[-1:]))) is None  # payload too short
    assert r.errors == {"truncated": 2, "decode": 1}


def test_wrong_toggle_is_counted():
    r = codec.Reassembler()
    frame = raw_frame()
    assert r.feed(with_data(frame, bytes(frame.data[:-1]) + bytes([frame.data[-1] | 0x20]))) is None
    frames = solution_frames()
    frames[0] = with_data(frames[0], bytes(frames[0].data[:-1]) + bytes([frames[0].data[-1] | 0x20]))
    assert feed(r, frames) == []
    assert r.errors == {"toggle": 2}
    (ok,) = feed(r, [raw_frame(1)])
    assert list(ok.payload.cmd) == [1, 2, 3, 4]


def test_non_dronecan_frames_are_counted():
    r = codec.Reassembler()
    assert r.feed(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\xc0")) is None
    assert r.feed(can.Message(arbitration_id=0x1000, is_extended_id=True, is_remote_frame=True)) is None
    assert r.errors == {"not_dronecan": 2}


def test_errors_are_logged(caplog):
    r = codec.Reassembler()
    with caplog.at_level(logging.DEBUG, logger="bench.canbus.codec"):
        frames = solution_frames()
        feed(r, frames[:2] + frames[3:])
    assert any("missing_frame" in rec.getMessage() for rec in caplog.records)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2**29 - 1), st.binary(max_size=8)), max_size=40))
def test_garbage_never_raises(frames):
    r = codec.Reassembler()
    for can_id, data in frames:
        r.feed(can.Message(arbitration_id=can_id, is_extended_id=True, data=data))
    # a good transfer still decodes after any garbage (its first frame restarts its id)
    assert len(feed(r, solution_frames(0))) == 1


def test_a_quiet_reassembler_counts_drops_but_does_not_warn(caplog):
    import logging

    import can as _can
    from bench.canbus import codec as _codec
    frame = _can.Message(arbitration_id=0x1001, is_extended_id=False, data=b"\x00\xc0")   # standard id: not DroneCAN
    for warn, expected in ((True, 1), (False, 0)):
        caplog.clear()
        reassembler = _codec.Reassembler(warn=warn)
        with caplog.at_level(logging.DEBUG, logger="bench.canbus.codec"):
            assert reassembler.feed(frame) is None
        assert reassembler.errors["not_dronecan"] == 1
        assert sum(r.levelno == logging.WARNING for r in caplog.records) == expected
