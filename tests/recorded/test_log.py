"""read_log: a bench run's bus.log gives back its telemetry columns, in every format and as users' logs come
(wall-clock times with jitter and gaps, lost frames, other traffic, classic or FD frames, other node ids)."""
from __future__ import annotations

import can
import numpy as np
import pytest
from support.recorded import drop, first_seconds, remap, rewrite, wall_clock

from bench.canbus import codec, ids
from bench.recorded import LOG_COLUMNS, LogError, NodeMap, read_log
from bench.metrics import evaluate
from bench.telemetry import Telemetry

SENSED = ("sensor_depth_m", "ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_p_radps", "gyro_q_radps",
          "gyro_r_radps", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2")
EXACT = ("cmd1", "cmd2", "cmd3", "cmd4", "gripper_cmd", "saturation", "controller_mode")


def _bench(run) -> Telemetry:
    return Telemetry.load(run.out_dir / "telemetry.csv")


def _same_samples(recorded: Telemetry, bench: Telemetry, names=SENSED + EXACT) -> None:
    """Each sample of ``recorded`` equals the bench's row at its time (telemetry.csv keeps 6-7 digits)."""
    rows = np.searchsorted(bench.time_s, recorded.time_s - 1e-6)
    assert np.allclose(bench.time_s[rows], recorded.time_s, atol=1e-9, rtol=0)
    for name in names:
        assert np.allclose(recorded[name], bench[name][rows], rtol=2e-5, atol=1e-5), name


def _rmse(telemetry: Telemetry, axis: str) -> float:
    return evaluate(telemetry, f"rmse_{axis}", None, signal="sensed")


@pytest.fixture(scope="module")
def quick_log(quick_run):
    return read_log(quick_run.out_dir / "bus.log")


def test_a_bench_log_gives_the_recorders_columns_at_its_rows(quick_run, quick_log):
    bench, recorded = _bench(quick_run), quick_log.telemetry
    assert np.array_equal(recorded.time_s, bench.time_s)        # one AHRS sample per step, t from 0
    _same_samples(recorded, bench)
    for name in ("ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad"):   # between setpoints: interpolated
        assert np.sqrt(np.mean((recorded[name] - bench[name]) ** 2)) < 0.01, name
    assert set(recorded.names) == set(LOG_COLUMNS)
    for name in ("depth_m", "x_m", "roll_rad", "F_ext_x_N", "object_x_m", "contact"):   # what only the bench knows
        assert name not in recorded


def test_the_reading_is_counted(quick_run, quick_log):
    stats = quick_log.stats
    assert stats.transfers["uavcan.equipment.ahrs.Solution"] == {int(ids.NodeId.AHRS): len(quick_log.telemetry)}
    assert stats.frames == stats.fd_frames >= sum(sum(n.values()) for n in stats.transfers.values())   # FD: 1 frame
    assert stats.lost == {} and stats.gaps == () and stats.dropped_samples == 0
    assert stats.ignored.get("uavcan.equipment.hardpoint.Command", 0) > 0        # traffic the run does not use
    assert stats.time_base["ahrs"] == stats.time_base["setpoint"] == "own timestamp"
    assert stats.time_base["depth"] == "frame time"
    assert len(quick_log.series["esc1"]) > 0 and len(quick_log.series["gripper"]) > 0


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".csv"])
def test_every_format_python_can_writes_reads_the_same(quick_run, tmp_path, suffix):
    bus_log = quick_run.out_dir / "bus.log"
    reference = read_log(rewrite(bus_log, tmp_path / "first.log", first_seconds(15.0))).telemetry
    other = read_log(rewrite(bus_log, tmp_path / f"first{suffix}", first_seconds(15.0))).telemetry
    assert len(other) == len(reference) > 1000
    for name in reference.names:
        assert np.allclose(other[name], reference[name], equal_nan=True, atol=1e-9), (suffix, name)


def test_wall_clock_times_with_drift_jitter_and_gaps(quick_run, tmp_path):
    bench = _bench(quick_run)
    path = rewrite(quick_run.out_dir / "bus.log", tmp_path / "pool.log",
                   wall_clock(jitter_s=0.0015, gaps=[(40.0, 42.0)], drift=2e-4))
    run = read_log(path)
    t = run.telemetry.time_s
    depth_t = run.series["depth"].time_s              # frame-timed, sent every 20 ms: on the AHRS's clock
    assert np.abs(depth_t - np.round(depth_t / 0.02) * 0.02).max() < 0.0015     # the jitter, not the drift
    missing = (bench.time_s >= 40.0) & (bench.time_s < 42.0)
    assert np.allclose(t, bench.time_s[~missing], atol=1e-6)       # placed by the AHRS's own timestamps
    assert [round(g.length_s, 2) for g in run.stats.gaps] == [2.01]
    _same_samples(run.telemetry, bench, ("ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad"))
    present = Telemetry({name: bench[name][~missing] for name in bench.names})
    for axis in ("depth_m", "roll_rad", "pitch_rad", "yaw_rad"):      # frame-timed depth: late by the jitter
        assert _rmse(run.telemetry, axis) == pytest.approx(_rmse(present, axis), rel=0.01), axis


def test_lost_frames_are_counted_and_never_give_wrong_samples(classic_run, tmp_path):
    bench = _bench(classic_run)
    run = read_log(rewrite(classic_run.out_dir / "bus.log", tmp_path / "lossy.log", drop(0.02)))
    assert run.stats.lost.get("missing_frame", 0) > 0
    assert 0.7 * len(bench) < len(run.telemetry) < len(bench)      # an ahrs.Solution is 5 classic frames
    _same_samples(run.telemetry, bench, ("ahrs_roll_rad", "ahrs_pitch_rad", "ahrs_yaw_rad", "gyro_r_radps"))


def test_other_traffic_is_ignored_and_counted(classic_run, tmp_path):
    foreign = [codec.encode(codec.message(ids.DataTypeId.ESC_RAW_COMMAND, cmd=[8000, 8000, 8000, 8000]),
                            source_node_id=99, transfer_id=k, priority=8) for k in range(32)]

    def inject(items):
        for k, frame in enumerate(items):
            yield frame
            if k % 50 == 0:
                for extra in foreign[k % 32]:
                    extra.timestamp = frame.timestamp
                    yield extra
                yield can.Message(timestamp=frame.timestamp, arbitration_id=0x123, is_extended_id=False, data=b"\1")
                yield can.Message(timestamp=frame.timestamp, arbitration_id=(16 << 24) | (15000 << 8) | 77,
                                  is_extended_id=True, data=b"\1\2\xc0")
    clean = read_log(classic_run.out_dir / "bus.log")
    busy = read_log(rewrite(classic_run.out_dir / "bus.log", tmp_path / "busy.log", inject))
    for name in clean.telemetry.names:
        assert np.array_equal(busy.telemetry[name], clean.telemetry[name], equal_nan=True), name
    assert busy.stats.transfers["uavcan.equipment.esc.RawCommand"][99] > 0
    assert busy.stats.ignored["uavcan.equipment.esc.RawCommand"] == busy.stats.transfers[
        "uavcan.equipment.esc.RawCommand"][99]
    assert busy.stats.ignored["(not_dronecan frames)"] > 0 and busy.stats.ignored["(unknown_type frames)"] > 0
    assert busy.stats.lost == clean.stats.lost == {}


def test_classic_frames_read_as_fd_frames_do(classic_run):
    run = read_log(classic_run.out_dir / "bus.log")
    assert run.stats.fd_frames == 0 and run.stats.frames > 5 * len(run.telemetry)   # ahrs.Solution: 5 frames
    _same_samples(run.telemetry, _bench(classic_run))


def test_the_frames_kind_can_be_forced(classic_run):
    path = classic_run.out_dir / "bus.log"
    assert len(read_log(path, fd=False).telemetry) == len(read_log(path).telemetry)
    with pytest.raises(LogError, match="no ahrs.Solution"):          # 8-byte frames taken as FD: all cut short
        read_log(path, fd=True)


def test_other_node_ids_are_mapped_with_nodes(classic_run, tmp_path):
    moved = rewrite(classic_run.out_dir / "bus.log", tmp_path / "moved.log", remap({10: 12, 21: 31, 40: 44, 50: 52}))
    with pytest.raises(LogError, match="no ahrs.Solution from the AHRS \\(node 40\\).*--nodes"):
        read_log(moved)
    run = read_log(moved, nodes=NodeMap(controller=12, esc1=31, ahrs=44, pilot=52))
    clean = read_log(classic_run.out_dir / "bus.log")
    for name in clean.telemetry.names:
        assert np.array_equal(run.telemetry[name], clean.telemetry[name], equal_nan=True), name
