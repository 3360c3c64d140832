"""The SLCAN adapter stand-in (bench/hil/slcan_adapter.py) as python-can's ``slcan`` interface and a terminal
see it: the Lawicel commands and answers, no echo of the host's own frames, classic frames only, and a bit
rate that bounds what reaches the bus."""
from __future__ import annotations

import os
import select
import time

import can
import pytest
from support.slcan import SerialRig

from bench.canbus import wait
from bench.canbus.bus import BusSpec, kernel_drops, open_bus, opened, receive_buffer_bytes
from bench.canbus.load import frame_bits

pytestmark = pytest.mark.timeout(120)


def slcan_bus(rig: SerialRig, bitrate: int = 1_000_000) -> can.BusABC:
    return can.Bus(interface="slcan", channel=rig.pty, bitrate=bitrate, sleep_after_open=0)


def frames_on(bus: can.BusABC, wanted, idle_s: float = 0.5) -> list[can.Message]:
    """Frames on ``bus`` that ``wanted(frame)`` picks, until it is quiet for ``idle_s``."""
    got = []
    while (msg := bus.recv(idle_s)) is not None:
        if wanted(msg):
            got.append(msg)
    return got


class Terminal:
    """The serial side by hand: write a command, read the answer bytes."""

    def __init__(self, path: str):
        self.fd = os.open(path, os.O_RDWR | os.O_NOCTTY)

    def ask(self, command: bytes, wait_s: float = 1.0) -> bytes:
        os.write(self.fd, command + b"\r")
        return self.read(wait_s, until=(b"\r", b"\a"))

    def read(self, wait_s: float, until=(b"\r", b"\a")) -> bytes:
        data, deadline = b"", time.monotonic() + wait_s
        while time.monotonic() < deadline and not data.endswith(until):
            if select.select([self.fd], [], [], max(0.0, deadline - time.monotonic()))[0]:
                data += os.read(self.fd, 1024)
        return data

    def close(self) -> None:
        os.close(self.fd)


def test_lawicel_commands_and_answers(tmp_path):
    with SerialRig(tmp_path) as rig, open_bus(rig.virtual) as other:
        term = Terminal(rig.pty)
        try:
            assert term.ask(b"T1234567820102") == b"\a"               # closed: refused
            assert term.ask(b"S9") == b"\r" and term.ask(b"S4") == b"\r" and term.ask(b"S8") == b"\r"
            assert term.ask(b"Y5") == b"\a" and term.ask(b"D12345678801") == b"\a"   # no CAN FD here
            assert term.ask(b"V") == b"V1013\r" and term.ask(b"N") == b"NUDRB\r"
            assert term.ask(b"O") == b"\r" and term.ask(b"O") == b"\a"  # open once
            assert term.ask(b"S3") == b"\a"                            # no bit rate change while open
            assert term.ask(b"F") == b"F00\r"
            assert term.ask(b"T0ABCDEF0301FF7E") == b"\r" and term.ask(b"t1232BEEF") == b"\r"
            sent = frames_on(other, lambda m: m.arbitration_id in (0x0ABCDEF0, 0x123))
            assert [(m.arbitration_id, m.is_extended_id, bytes(m.data)) for m in sent] == \
                [(0x0ABCDEF0, True, b"\x01\xff\x7e"), (0x123, False, b"\xbe\xef")]
            assert term.ask(b"T1FFFFFFF9") == b"\a"                    # 9 bytes: malformed
            assert term.ask(b"Z1") == b"\r"
            other.send(can.Message(arbitration_id=0x1555, data=b"\x42", is_extended_id=True))
            line = term.read(2.0)
            assert line.startswith(b"T00001555142") and len(line) == len(b"T00001555142") + 4 + 1   # + ms stamp
            assert 0 <= int(line[12:16], 16) < 60000
            assert term.ask(b"C") == b"\r" and term.ask(b"t1230") == b"\a"
        finally:
            term.close()


def test_python_can_slcan_both_ways_without_echo(tmp_path):
    with SerialRig(tmp_path) as rig, open_bus(rig.virtual) as other:
        bus = slcan_bus(rig)
        try:
            assert bus.get_version(2.0) == (10, 13) and bus.get_serial_number(2.0) == "UDRB"
            bus.send(can.Message(arbitration_id=0x18E5C849, data=bytes(range(8)), is_extended_id=True))
            seen = frames_on(other, lambda m: m.arbitration_id == 0x18E5C849)
            assert len(seen) == 1 and bytes(seen[0].data) == bytes(range(8)) and not seen[0].is_fd
            other.send(can.Message(arbitration_id=0x0803E828, data=b"\x16\x00", is_extended_id=True))
            got = frames_on(bus, lambda m: True)
            assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(0x0803E828, b"\x16\x00")]   # not its own
            with open_bus(BusSpec(rig.virtual.interface, rig.virtual.channel, {**rig.virtual.options, "fd": True})) \
                    as fd_node:
                fd_node.send(can.Message(arbitration_id=0x1234, data=bytes(12), is_extended_id=True, is_fd=True))
                assert frames_on(bus, lambda m: True) == []             # an FD frame never reaches a classic host
        finally:
            bus.shutdown()
    stats = rig.stats()
    assert stats["to_bus"] == 1 and stats["from_bus"] == 1          # the FD frame was not forwarded


def test_the_bit_rate_bounds_what_reaches_the_bus_and_overflow_is_counted(tmp_path):
    bitrate, count = 100_000, 600
    with SerialRig(tmp_path, "--tx-queue", "32") as rig, open_bus(rig.virtual) as other:
        bus = slcan_bus(rig, bitrate)
        try:
            t0 = time.monotonic()
            for i in range(count):
                bus.send(can.Message(arbitration_id=0x1000000 + i, data=bytes(8), is_extended_id=True))
            offered_s = time.monotonic() - t0
            seen = frames_on(other, lambda m: 0x1000000 <= m.arbitration_id < 0x1000000 + count, idle_s=1.0)
        finally:
            bus.shutdown()
    stats = rig.stats()
    assert stats["to_bus"] == len(seen) and stats["to_bus"] + stats["dropped_tx_full"] == count
    ids_seen = [m.arbitration_id for m in seen]
    assert ids_seen == sorted(ids_seen)                                  # in the order sent
    fastest_s = frame_bits(8, worst=False)[0] / bitrate                  # an 8-byte frame without stuff bits
    span = seen[-1].timestamp - seen[0].timestamp
    # at least the transmit queue's 32 frames go out, however fast they were offered; never faster than the wire
    assert len(seen) >= 32 and span >= (len(seen) - 1) * fastest_s * 0.95
    if offered_s < count * fastest_s:                                    # offered faster than the wire: overflow
        assert stats["dropped_tx_full"] > 0


def test_an_unplugged_adapter_is_a_bus_error_for_python_can(tmp_path):
    with SerialRig(tmp_path) as rig:
        bus = slcan_bus(rig)
        try:
            rig.unplug()
            with pytest.raises(can.CanOperationError):
                for _ in range(50):
                    bus.recv(0.05)
                    bus.send(can.Message(arbitration_id=0x10, data=b"\x01", is_extended_id=True))
        finally:
            try:
                bus.shutdown()
            except can.CanError:
                bus.serialPortOrig.close()


def test_a_poll_reads_past_the_adapters_acknowledgements(tmp_path):
    """python-can's slcan returns no frame for an acknowledgement line; the bench's poll (``wait.recv`` with
    timeout 0) goes on while the serial port holds more, so frames behind acknowledgements are not left."""
    with SerialRig(tmp_path) as rig, open_bus(rig.virtual) as other:
        bus = slcan_bus(rig)
        try:
            for i in range(5):
                other.send(can.Message(arbitration_id=0x2000 + i, data=b"\x01", is_extended_id=True))
                bus.send(can.Message(arbitration_id=0x3000 + i, data=b"\x02", is_extended_id=True))   # one ack each
            time.sleep(0.5)                                            # all of it in the pty now
            polled = []
            while (msg := wait.recv(bus, 0.0)) is not None:
                polled.append(msg.arbitration_id)
            assert polled == [0x2000 + i for i in range(5)]
        finally:
            bus.shutdown()


def test_a_serial_port_is_no_socket():
    """The socket counters of a bus whose descriptor is a serial port (a pipe here) are unknown, not an error."""
    read, write = os.pipe()

    class SerialLike(can.BusABC):
        def __init__(self):
            super().__init__(channel="pipe")

        def send(self, msg, timeout=None):
            pass

        def _recv_internal(self, timeout):
            return None, False

        def fileno(self):
            return read

    try:
        bus = SerialLike()
        assert receive_buffer_bytes(bus) is None and kernel_drops(bus) is None
    finally:
        os.close(read)
        os.close(write)


def test_a_bus_that_fails_its_shutdown_still_closes(tmp_path):
    with SerialRig(tmp_path) as rig:
        with pytest.raises(can.CanOperationError):
            with opened(BusSpec.parse(rig.slcan)) as bus:
                rig.unplug()
                for _ in range(50):
                    bus.recv(0.05)
                    bus.send(can.Message(arbitration_id=0x10, data=b"\x01", is_extended_id=True))
        assert not bus.serialPortOrig.is_open                         # the error that ended it stays the one raised
