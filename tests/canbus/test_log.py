"""CAN logs on simulated time: python-can writes, reads and replays them; bench decode prints them."""
from __future__ import annotations

import io
import random
import sys
from pathlib import Path

import can
import dronecan
import pytest
from dronecan.transport import CompoundValue
from support.codec import MESSAGE_TYPES, random_compound

from bench.canbus import codec, compiled
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.log import LogError, SimTimeLogger, compact, decode_command, decode_log, format_transfer
from bench.canbus.node import Node


class SimClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


#: frames per step of record_run: ahrs.Solution (5 classic frames or 1 FD frame) + one RawCommand
FRAMES_PER_STEP = {False: 6, True: 2}


def record_run(path: Path, fd: bool = True) -> list[float]:
    """Two nodes on a fresh default bus, a logger on the bench node; returns the sim times of the frames."""
    clock = SimClock()
    spec = BusSpec.fresh_default(fd=fd)
    logger = SimTimeLogger(path, clock)
    times = []
    with (Node(open_bus(spec), NodeId.BENCH, listeners=[logger]) as bench,
          Node(open_bus(spec), NodeId.CONTROLLER) as ctrl):
        for step in range(5):
            clock.t = 1.0 + 0.01 * step
            bench.publish(codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": int(clock.t * 1e6)},
                                        angular_velocity=[0.5, 0.25, -0.125]), priority=8)
            ctrl.publish(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[step, -step, 100, 8191]), priority=8)
            got = bench.receive(1.0)                                  # bench logs its own echo and ctrl's frame
            assert got is not None and got.source_node_id == NodeId.CONTROLLER
            times += [clock.t] * FRAMES_PER_STEP[fd]
    logger.stop()
    logger.stop()  # twice is fine
    assert logger.frames == 5 * FRAMES_PER_STEP[fd]
    return times


@pytest.mark.parametrize("fd", [True, False], ids=["fd", "classic"])
@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf"])
def test_log_round_trip_through_python_can(tmp_path: Path, suffix: str, fd: bool):
    path = tmp_path / f"bus{suffix}"
    times = record_run(path, fd)
    frames = list(can.LogReader(path))
    assert len(frames) == 5 * FRAMES_PER_STEP[fd]
    assert all(f.is_extended_id and f.is_fd == fd for f in frames)
    assert all(len(f.data) <= 8 for f in frames) or fd
    assert any(len(f.data) > 8 for f in frames) == fd
    stamps = [f.timestamp for f in frames]
    if suffix in (".asc", ".blf"):  # python-can keeps times before 1990 relative to the first frame
        stamps = [s + times[0] for s in stamps]
    assert stamps == pytest.approx(times, abs=1e-6)
    decoded = [item for _, item in decode_log(path)]
    assert [t.data_type_id for t in decoded] == [DataTypeId.AHRS_SOLUTION, DataTypeId.ESC_RAW_COMMAND] * 5
    assert [list(t.payload.cmd) for t in decoded[1::2]] == [[k, -k, 100, 8191] for k in range(5)]
    assert [t.payload.timestamp.usec for t in decoded[::2]] == [int((1.0 + 0.01 * k) * 1e6) for k in range(5)]


@pytest.mark.parametrize("fd", [True, False], ids=["fd", "classic"])
def test_can_player_replays_a_bench_log(tmp_path: Path, monkeypatch, capsys, fd: bool):
    path = tmp_path / "bus.log"
    record_run(path, fd)
    import can.player
    with Node(can.Bus(interface="virtual", channel="bench_replay"), NodeId.PILOT) as listener:
        monkeypatch.setattr(sys, "argv", ["can.player", "-i", "virtual", "-c", "bench_replay",
                                          "--ignore-timestamps", str(path)])
        can.player.main()
        got = listener.drain()
    assert [t.data_type_id for t in got] == [DataTypeId.AHRS_SOLUTION, DataTypeId.ESC_RAW_COMMAND] * 5


@pytest.mark.parametrize("suffix", [".log", ".blf"])
def test_flushed_log_is_readable_before_stop(tmp_path: Path, suffix: str):
    path = tmp_path / f"crash{suffix}"
    logger = SimTimeLogger(path, lambda: 2.5)
    for frame in codec.encode(codec.message(DataTypeId.NODE_STATUS, uptime_sec=2), source_node_id=21,
                              transfer_id=0, priority=24) * 3:
        logger.on_message_received(frame)
    logger.flush()                                                    # what the periodic flush does
    frames = list(can.LogReader(path))                                # as a crash would leave it
    assert [bytes(f.data) for f in frames] == [bytes(frame.data)] * 3
    if suffix == ".log":
        assert [f.timestamp for f in frames] == [2.5] * 3
    logger.stop()


def test_periodic_flush_happens_without_stop(tmp_path: Path):
    path = tmp_path / "periodic.log"
    logger = SimTimeLogger(path, lambda: 0.0, flush_period_s=0.0)
    logger.on_message_received(can.Message(arbitration_id=0x1001, is_extended_id=True, data=b"\x00\xc0"))
    assert len(list(can.LogReader(path))) == 1
    logger.stop()


def test_decode_command_prints_messages_and_dropped_frames(tmp_path: Path):
    path = tmp_path / "mixed.log"
    logger = SimTimeLogger(path, lambda: 0.25)
    good = codec.encode(codec.message(DataTypeId.HARDPOINT_COMMAND, hardpoint_id=0, command=1),
                        source_node_id=NodeId.CONTROLLER, transfer_id=1, priority=16)
    bad = can.Message(arbitration_id=(16 << 24) | (12345 << 8) | 21, is_extended_id=True, data=b"\x01\xc0")
    for frame in good + [bad]:
        logger.on_message_received(frame)
    logger.stop()
    out = io.StringIO()
    assert decode_command(path, out) == 0
    lines = out.getvalue().splitlines()
    assert lines[0] == "    0.250000  CONTROLLER(10)  uavcan.equipment.hardpoint.Command  hardpoint_id=0 command=1"
    assert "!unknown_type" in lines[1] and "id=10303915" in lines[1]
    assert lines[2] == "# 1 transfers; dropped: unknown_type 1"


def test_format_transfer_compacts_nested_values():
    sol = codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": 7}, orientation_xyzw=[0, 0, 0, 1])
    line = format_transfer(1.5, codec.Transfer(DataTypeId.AHRS_SOLUTION, 40, 0, 8, sol))
    assert line.startswith("    1.500000  AHRS(40)        uavcan.equipment.ahrs.Solution  timestamp={usec=7} "
                           "orientation_xyzw=[0, 0, 0, 1] orientation_covariance=[]")
    assert "node(99)" in format_transfer(0.0, codec.Transfer(DataTypeId.NODE_STATUS, 99, 0, 24,
                                                             codec.message(DataTypeId.NODE_STATUS)))
    assert "!crc" in format_transfer(0.0, LogError("crc", can.Message(arbitration_id=1, is_extended_id=True)))


def test_missing_or_unknown_log_is_a_clear_error(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="no-such.log: no such file"):
        decode_command(tmp_path / "no-such.log")
    (tmp_path / "notes.xyz").write_text("hello")
    with pytest.raises(ValueError, match=r"notes.xyz.*expected a format python-can reads"):
        decode_log(tmp_path / "notes.xyz")


@pytest.mark.parametrize("seed", range(3))
def test_records_print_as_their_dronecan_values(seed):
    """bench decode prints the fast Reassembler's records as it printed dronecan values."""
    rnd = random.Random(seed)
    for dtype in MESSAGE_TYPES:
        if compiled.supports(dtype):
            value = random_compound(dtype, rnd)
            assert compact(compiled.from_dronecan(value)) == compact(value), dtype.full_name
    log_type = dronecan.TYPENAMES["uavcan.protocol.debug.LogMessage"]
    for text in ("controller up", "h\u00e9llo", b"\xff\xfe"):
        record = compiled.record_class(log_type)(source="ctrl", text=text)
        assert compact(record) == compact(CompoundValue(log_type, source="ctrl", text=text))
    assert compact(compiled.record_class(log_type)(text="up")).endswith("source='' text='up'")


def _mixed_log(path: Path) -> Path:
    logger = SimTimeLogger(path, lambda: 0.5)
    messages = [(NodeId.CONTROLLER, codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[1, -2, 3, 4])),
                (NodeId.ESC2, codec.message(DataTypeId.ESC_STATUS, esc_index=1, rpm=1200)),
                (NodeId.CONTROLLER, codec.message(DataTypeId.NODE_STATUS, uptime_sec=3))]
    for node, message in messages:
        for frame in codec.encode(message, source_node_id=node, transfer_id=0, priority=16):
            logger.on_message_received(frame)
    logger.stop()
    return path


def test_decode_filters_by_type_and_node_and_writes_json_lines(tmp_path: Path):
    import json

    from bench.canbus.log import LogFilter
    path = _mixed_log(tmp_path / "mixed.log")
    out = io.StringIO()
    decode_command(path, out, keep=LogFilter(types=("RawCommand",)))
    assert [line.split()[2] for line in out.getvalue().splitlines()[:-1]] == ["uavcan.equipment.esc.RawCommand"]
    out = io.StringIO()
    decode_command(path, out, keep=LogFilter(nodes=("controller",)), json_lines=True)
    rows = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [r["type"] for r in rows] == ["uavcan.equipment.esc.RawCommand", "uavcan.protocol.NodeStatus"]
    assert rows[0] == {"time_s": 0.5, "source": 10, "type": "uavcan.equipment.esc.RawCommand",
                       "data_type_id": int(DataTypeId.ESC_RAW_COMMAND), "fields": {"cmd": [1, -2, 3, 4]}}
    out = io.StringIO()
    decode_command(path, out, keep=LogFilter(types=("1034",), nodes=("23",)))   # ESC 3 sent nothing
    assert out.getvalue().splitlines() == ["# 3 transfers; dropped: none"]
    with pytest.raises(ValueError, match="--node 'bogus': expected a node id"):
        LogFilter(nodes=("bogus",))


def test_a_garbage_file_with_a_log_suffix_is_a_clear_error(tmp_path: Path, capsys):
    from bench.cli import main
    path = tmp_path / "garbage.log"
    path.write_text("hello world\nthis is not a CAN log\n")
    with pytest.raises(ValueError, match="not a CAN log python-can can read: after 0 frames"):
        list(decode_log(path))
    assert main(["decode", str(path)]) == 2
    assert "garbage.log: not a CAN log" in capsys.readouterr().err
