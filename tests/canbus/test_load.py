"""Bus load: bits per frame (classic CAN, CAN FD's two rates), the traffic recorded from the run's own restbus and
the shipped controller, checked against what a run put on its bus, and the refusal of a real bus too slow for it
(and of a serial bus that the controller the bench starts would have to share)."""
from __future__ import annotations

import json
import random

import can
import pytest
from support.slcan import SerialRig, bench_run, scenario

from bench.canbus import ids
from bench.canbus.bus import BusSpec
from bench.canbus.load import by_type, frame_bits, stuff_bits
from bench.cosim.restbus import ESC_STATUS_RATE_HZ
from bench.cosim.traffic import REAL_ESC_STATUS_HZ, run_load, traffic
from bench.scenario import loader, resolve_scenario

SLCAN_1M = BusSpec.parse("slcan:/dev/ttyACM0,bitrate=1000000")
FD_1_5 = BusSpec("pcan", "PCAN_USBBUS1", {"fd": True, "bitrate": 1_000_000, "data_bitrate": 5_000_000})


@pytest.fixture(scope="module")
def ball():
    return loader.load(resolve_scenario("ball"))


def test_classic_frames_take_their_bits_with_worst_case_stuffing():
    assert frame_bits(8) == (160, 0) and frame_bits(0) == (80, 0)      # 29-bit ids: the textbook worst cases
    assert frame_bits(8, worst=False) == (131, 0)
    rng = random.Random(7)
    for n in range(9):
        for _ in range(50):
            data = bytes(rng.randrange(256) for _ in range(n))
            stuffed = stuff_bits(rng.randrange(1 << 29), data)
            assert 0 <= stuffed <= frame_bits(n)[0] - frame_bits(n, worst=False)[0]
    assert stuff_bits(0, bytes(8)) > stuff_bits(0x0AAAAAAA, b"\x55" * 8)   # runs of equal bits are stuffed


def test_fd_frames_split_their_bits_between_the_two_rates():
    nominal, fast = frame_bits(64, fd=True)
    assert nominal == frame_bits(0, fd=True)[0]                         # the arbitration phase does not grow
    assert fast > 8 * 64 and frame_bits(20, fd=True)[1] - frame_bits(16, fd=True)[1] > 32   # CRC-21 above 16 bytes
    assert frame_bits(9, fd=True) == frame_bits(12, fd=True)            # 9 bytes travel as 12
    assert sum(frame_bits(8, fd=True, brs=False)) > frame_bits(8)[0]    # FD costs more at one rate
    one_fd = nominal / 1e6 + fast / 5e6
    assert one_fd < 8 * frame_bits(8)[0] / 1e6                          # 64 bytes in one FD frame beat eight classic


def test_the_traffic_is_the_restbus_and_the_controller_contract(ball):
    streams = {(s.node_id, s.type_name): s for s in traffic(ball, fd=False)}
    ahrs = streams[(ids.NodeId.AHRS, "uavcan.equipment.ahrs.Solution")]
    answers = streams[(ids.NodeId.CONTROLLER, "uavcan.equipment.esc.RawCommand")]
    assert ahrs.transfers_per_s == pytest.approx(ball.sensors.ahrs_rate_hz)
    assert answers.transfers_per_s == ahrs.transfers_per_s               # one answer per sample
    assert ahrs.frames_per_s > ahrs.transfers_per_s                       # multi-frame on classic CAN
    for node in ids.ESC_NODES:
        assert streams[(node, "uavcan.equipment.esc.Status")].transfers_per_s == pytest.approx(ESC_STATUS_RATE_HZ)
        assert streams[(node, "uavcan.protocol.NodeStatus")].transfers_per_s == pytest.approx(1.0)
    real = {(s.node_id, s.type_name): s for s in traffic(ball, fd=False, real_esc=[1])}
    assert real[(ids.NodeId.ESC2, "uavcan.equipment.esc.Status")].transfers_per_s == pytest.approx(REAL_ESC_STATUS_HZ)
    fd = {(s.node_id, s.type_name): s for s in traffic(ball, fd=True)}
    assert fd[(ids.NodeId.AHRS, "uavcan.equipment.ahrs.Solution")].frames_per_s == ball.sensors.ahrs_rate_hz


def test_the_load_of_the_ball_at_1_mbit_classic_and_fd_1_5(ball):
    classic, fd = run_load(ball, SLCAN_1M), run_load(ball, FD_1_5)
    assert classic.real and not classic.fd and not classic.assumed and fd.fd
    assert 5.0 < classic.worst_pct < 50.0 and classic.expected_pct < classic.worst_pct
    assert fd.worst_pct < classic.worst_pct and fd.frames_per_s < classic.frames_per_s
    assert classic.problem() is None and "bus load:" in classic.lines()[0] and len(classic.lines()) == 1
    slow = run_load(ball, BusSpec.parse("slcan:/dev/ttyACM0,bitrate=125000"))
    assert slow.worst_pct == pytest.approx(8 * classic.worst_pct, rel=1e-9)
    assert "cannot fit" in slow.problem() and "warning" in slow.lines()[1]
    virtual = run_load(ball, BusSpec.fresh_default())
    assert not virtual.real and virtual.assumed and virtual.problem() is None
    summary = classic.summary()
    assert json.loads(json.dumps(summary)) == summary
    assert sum(m["frames_per_s"] for m in summary["messages"]) == pytest.approx(summary["frames_per_s"], abs=0.5)
    assert by_type(classic)["uavcan.equipment.esc.RawCommand"] == pytest.approx(ball.sensors.ahrs_rate_hz)


def test_a_run_sends_the_frames_its_load_counts(tmp_path):
    """The bench's side of the recorded traffic against the frames a run put on a classic bus."""
    spec = BusSpec.fresh_default(fd=False)
    code, summary, text = bench_run(scenario(tmp_path, 3.0), tmp_path / "run", str(spec))
    assert code == 0, text
    load = summary["counters"]["bus_load"]
    assert "bus load:" in text and load["fd"] is False and load["real_bus"] is False
    bench_nodes = {int(n) for n in ids.BENCH_NODES}
    per_s = sum(m["frames_per_s"] for m in load["messages"] if m["node_id"] in bench_nodes)
    sent_per_s = summary["counters"]["frames_sent"] / summary["sim_time_s"]
    assert sent_per_s == pytest.approx(per_s, rel=0.05)
    answers = next(m for m in load["messages"] if m["type"] == "uavcan.equipment.esc.RawCommand")
    assert summary["counters"]["commands_received"] / summary["sim_time_s"] == pytest.approx(answers["frames_per_s"])
    # the controller's side (its contract and the cadence of ids.py) against what the shipped controller sent
    controller = sum(m["frames_per_s"] for m in load["messages"] if m["node_id"] == ids.NodeId.CONTROLLER)
    logged = [f for f in can.LogReader(tmp_path / "run" / "bus.log")
              if f.arbitration_id & 0x7F == ids.NodeId.CONTROLLER and not f.arbitration_id >> 7 & 1 and f.timestamp > 0]
    assert len(logged) / summary["sim_time_s"] == pytest.approx(controller, rel=0.05)


def test_a_real_bus_too_slow_for_the_run_is_refused(tmp_path):
    with SerialRig(tmp_path) as rig:
        out = tmp_path / "run"
        code, _, text = bench_run(scenario(tmp_path, 3.0), out, rig.slcan.replace("bitrate=1000000", "bitrate=125000"),
                                  "--controller", "none")
        assert code == 2, text
        assert "cannot fit" in text and "of 0.125 Mbit/s classic CAN" in text and not out.exists()
        code, summary, text = bench_run(scenario(tmp_path, 3.0, startup_timeout_s=1.0), out,
                                        rig.slcan.replace("bitrate=1000000", "bitrate=250000"), "--controller", "none")
    assert code == 3 and "warning: the bus load is above 50 %" in text, text
    load = summary["counters"]["bus_load"]
    assert load["load_worst_pct"] > 50 and load["bitrate"] == 250000 and load["real_bus"]


def test_a_serial_bus_is_refused_to_a_controller_the_bench_would_start(tmp_path):
    with SerialRig(tmp_path) as rig:
        code, _, text = bench_run(scenario(tmp_path, 3.0), tmp_path / "run", rig.slcan)
    assert code == 2 and "a serial port has one owner" in text and "--controller none" in text, text
    assert not (tmp_path / "run").exists()
