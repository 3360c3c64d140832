"""The bus benchmark runs end to end on a small load (figures are printed, not asserted on speed)."""
from __future__ import annotations

from bench.benchmarks import bus as bus_benchmark


def test_bus_benchmark_reports_every_figure(capsys):
    results = bus_benchmark.run(frames=500, round_trip_count=50, repeats=20)
    assert 0 <= results["frames_lost"] <= 500
    for key in ("send_frames_per_s", "receive_frames_per_s", "frame_round_trips_per_s", "transfer_round_trips_per_s",
                "ahrs.Solution encode us", "ahrs.Solution decode us", "esc.RawCommand encode us",
                "esc.RawCommand decode us"):
        assert results[key] > 0, key
    assert results["ahrs.Solution frames"] == 5 and results["esc.RawCommand frames"] == 1
    out = capsys.readouterr().out
    # default bus: hop_limit=0
    assert "bus benchmark on udp_multicast:[ff11:" in out and "ahrs.Solution decode us" in out
