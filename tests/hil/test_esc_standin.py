"""The ESC stand-in (bench/hil/esc_standin.py) behaves like ESCs on the bus: a separate process,
its own python-can bus and stock dronecan framing, answering RawCommand with esc.Status."""
from __future__ import annotations

import subprocess
import sys
import time

import pytest

from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.cosim.process import die_with_parent

D = ids.DataTypeId


def _drive(spec: BusSpec, cmd: list[int], seconds: float, fd: bool = True) -> dict[int, tuple[int, int]]:
    """Send ``cmd`` at 100 Hz for ``seconds`` of wall time as the controller; the last
    (esc_index, rpm) each ESC node reported."""
    seen: dict[int, tuple[int, int]] = {}
    with open_bus(spec) as bus:
        reassembler, k = codec.Reassembler(), 0
        deadline = time.monotonic() + 60.0                  # until the stand-in speaks (a loaded machine is slow)
        while (msg := bus.recv(0.5)) is None or not msg.is_extended_id:
            assert time.monotonic() < deadline, "the stand-in never spoke"
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            for frame in codec.encode(codec.message(D.ESC_RAW_COMMAND, cmd=cmd), source_node_id=ids.NodeId.CONTROLLER,
                                      transfer_id=k & 0x1F, priority=ids.PRIORITY_HIGH, fd=fd):
                bus.send(frame)
            k += 1
            until = time.monotonic() + 0.01
            while (msg := bus.recv(max(0.0, until - time.monotonic()))) is not None:
                transfer = reassembler.feed(msg)
                if transfer is not None and transfer.data_type_id == D.ESC_STATUS:
                    seen[transfer.source_node_id] = (transfer.payload.esc_index, transfer.payload.rpm)
    return seen


@pytest.fixture
def standin():
    started = []

    def start(spec: BusSpec, *args: str) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, "-m", "bench.hil.esc_standin", "--bus", str(spec), *args],
                                preexec_fn=die_with_parent())
        started.append(proc)
        return proc
    yield start
    for proc in started:
        proc.terminate()
        proc.wait(10)


@pytest.mark.parametrize("fd", [True, False], ids=["fd", "classic"])
def test_the_standin_answers_raw_commands_with_esc_status(standin, fd):
    spec = BusSpec.fresh_default(fd=fd)
    standin(spec)
    seen = _drive(spec, [4000, -4000, 8191, 100], seconds=1.5, fd=fd)    # 100 is inside the 3 % dead band
    assert sorted(seen) == [int(n) for n in ids.ESC_NODES]
    index = {node: seen[node][0] for node in seen}
    assert index == {int(n): i for i, n in enumerate(ids.ESC_NODES)}
    rpm = [seen[int(n)][1] for n in ids.ESC_NODES]
    assert rpm[0] == -rpm[1] and 1400 < rpm[0] < 1800                # linear above the dead band, lag settled
    assert rpm[2] == pytest.approx(3500, abs=5) and rpm[3] == 0


def test_the_standin_stands_in_for_a_subset_and_can_be_misconfigured(standin):
    spec = BusSpec.fresh_default()
    standin(spec, "--thrusters", "2", "--index-offset", "1")
    seen = _drive(spec, [0, 0, 8191, 0], seconds=1.0)
    assert list(seen) == [int(ids.NodeId.ESC2)]
    index, rpm = seen[int(ids.NodeId.ESC2)]
    assert index == 2 and rpm == pytest.approx(3500, abs=5)          # node 22 reports index 2, not 1
