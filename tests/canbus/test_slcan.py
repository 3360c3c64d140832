"""bench.canbus.slcan: python-can's slcan bus reading whole lines from the serial port, through the SLCAN
stand-in adapter on a pseudo-terminal: every frame arrives, in order, as python-can's own class gives it."""
from __future__ import annotations

import time

import can
import pytest
from can.interfaces.slcan import slcanBus

from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.slcan import SlcanBus
from support.slcan import SerialRig


def frames(n: int) -> list[can.Message]:
    return [can.Message(arbitration_id=0x1000 + i, data=bytes([i % 256] * (i % 9)), is_extended_id=True)
            for i in range(n)]


def received(cls, rig: SerialRig, sent: list[can.Message]) -> list[tuple[int, bytes]]:
    bus = cls(channel=rig.pty, bitrate=1_000_000, sleep_after_open=0)
    source = can.Bus(interface="udp_multicast", channel=rig.virtual.channel, **rig.virtual.options)
    try:
        time.sleep(0.3)                          # the adapter open on both sides
        for msg in sent:                         # in bursts: several lines wait in the port at once
            source.send(msg)
        got, deadline = [], time.monotonic() + 20.0
        while len(got) < len(sent) and time.monotonic() < deadline:
            msg = bus.recv(0.1)
            if msg is not None:
                got.append((msg.arbitration_id, bytes(msg.data)))
        return got
    finally:
        bus.shutdown()
        source.shutdown()


@pytest.fixture
def rig(tmp_path):
    rig = SerialRig(tmp_path)
    yield rig
    for proc in rig.processes:
        proc.kill()
        proc.wait(10)


def test_every_frame_arrives_in_order_as_python_cans_slcan_gives_it(rig):
    sent = frames(60)
    expected = [(m.arbitration_id, bytes(m.data)) for m in sent]
    assert received(SlcanBus, rig, sent) == expected
    assert received(slcanBus, rig, sent) == expected


def test_the_bench_opens_an_slcan_spec_with_it(rig):
    with open_bus(BusSpec.parse(rig.slcan)) as bus:
        assert isinstance(bus, SlcanBus)


def test_a_line_is_taken_whole_and_the_rest_kept():
    bus = SlcanBus.__new__(SlcanBus)             # the line splitter alone, on a buffer of two lines and a part
    bus._buffer = bytearray(b"T0000100120102\r\az\rT00")
    assert [bus._next_line(), bus._next_line(), bus._next_line(), bus._next_line()] == [
        "T0000100120102\r", "\a", "z\r", None]
    assert bus._buffer == bytearray(b"T00")
