"""SimTimeLogger stamps frames with simulated time without changing the frame it was given."""
from __future__ import annotations

from pathlib import Path

import can
import pytest

from bench.canbus.log import SimTimeLogger


@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".csv"])
def test_frames_keep_their_own_timestamp_and_the_log_gets_simulated_time(tmp_path: Path, suffix: str):
    now = [0.0]
    path = tmp_path / f"bus{suffix}"
    frames = [can.Message(timestamp=1e9 + k, arbitration_id=0x1801550A + k, is_extended_id=True,
                          data=bytes([k] * 8)) for k in range(5)]
    with SimTimeLogger(path, clock=lambda: now[0]) as logger:
        for k, frame in enumerate(frames):
            now[0] = 0.01 * k
            logger.on_message_received(frame)
    assert [f.timestamp for f in frames] == [1e9 + k for k in range(5)]
    read = list(can.LogReader(path))
    assert [f.arbitration_id for f in read] == [f.arbitration_id for f in frames]
    assert [bytes(f.data) for f in read] == [bytes(f.data) for f in frames]
    times = [f.timestamp - read[0].timestamp for f in read]      # ASC/BLF store times from the first frame
    assert times == pytest.approx([0.01 * k for k in range(5)], abs=1e-6)


def test_a_failing_writer_still_leaves_the_frame_as_it_was(tmp_path: Path, monkeypatch):
    frame = can.Message(timestamp=42.0, arbitration_id=1, is_extended_id=True, data=b"\x01")
    logger = SimTimeLogger(tmp_path / "bus.log", clock=lambda: 3.0)
    seen = []

    def broken(msg):
        seen.append(msg.timestamp)
        raise OSError("disk full")
    monkeypatch.setattr(logger._writer, "on_message_received", broken)
    with pytest.raises(OSError):
        logger.on_message_received(frame)
    assert seen == [3.0] and frame.timestamp == 42.0
    logger.stop()
