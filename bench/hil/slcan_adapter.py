"""A stand-in for a USB-serial SLCAN adapter (CANable and the like): ``python -m bench.hil.slcan_adapter --bus SPEC``.

A separate process that opens a pseudo-terminal, prints the path of its serial end
(``/dev/pts/N``, or the ``--link`` given: give it to the bench as ``--bus slcan:/dev/pts/N,bitrate=1000000``) and
speaks the Lawicel/SLCAN ASCII protocol there as python-can's ``slcan`` interface and a
CANable do, bridged to a virtual classic-CAN bus (``udp_multicast:[GROUP]:PORT,fd=false``,
hop limit 0) on which the controller and the ESC stand-ins live.  Commands end with
``\\r``; the adapter answers ``\\r`` (done) or ``\\a`` (refused):

* ``S0``-``S8`` bitrate 10 kbit/s - 1 Mbit/s (``S9``: 83.3 kbit/s), while closed; ``O`` open,
  ``L`` open listen-only, ``C`` close;
* ``tIIILDD..`` / ``TIIIIIIIILDD..`` send a classic frame (``rIIIL`` / ``RIIIIIIIIL`` remote),
  answered ``\\r`` as a CANable does; refused while closed, listen-only, or with the transmit queue full;
  CAN FD frames (``d``, ``D``, ``b``, ``B``, ``Y``) are refused: a classic adapter;
* ``Z1`` / ``Z0`` receive time stamps on / off (4 hex digits of ms, 0-59999, after the data);
* ``F`` status flags (``FXX``: 0x02 transmit queue full, 0x08 data overrun, cleared when read);
  ``V`` / ``v`` version, ``N`` serial number.

As the hardware does: the bench's own frames are not echoed back to it; only classic frames
of at most 8 bytes pass; frames received from the bus reach the serial side in batches, one
per USB poll (``--usb-poll-ms``); and the bit rate bounds the traffic: every frame on the
bus takes its bits (the frame's own bit stuffing, :func:`bench.canbus.load.stuff_bits`) of
bus time, the bench's frames wait in a transmit queue of ``--tx-queue`` frames for a free bus
(beyond it they are refused and counted), and frames for the bench wait in a receive queue of
``--rx-queue`` frames while the serial side does not take them (beyond it: overrun, dropped,
counted).  SIGINT/SIGTERM: the pty is closed (the adapter unplugged) and the counters are
printed as one JSON line on stderr (also to ``--stats FILE``).
"""
from __future__ import annotations

import argparse
import collections
import errno
import json
import os
import select
import signal
import sys
import time
import tty
from typing import Sequence

import can

from ..canbus.bus import BusSpec, open_bus
from ..canbus.identity import NodeIdentity
from ..canbus.load import frame_bits, stuff_bits

BITRATES = {b"S0": 10_000, b"S1": 20_000, b"S2": 50_000, b"S3": 100_000, b"S4": 125_000, b"S5": 250_000,
            b"S6": 500_000, b"S7": 750_000, b"S8": 1_000_000, b"S9": 83_300}
OK, ERROR = b"\r", b"\a"
VERSION = b"V1013\r"                  # hardware 10, software 13 (python-can reads two digits each)
SERIAL_NUMBER = b"NUDRB\r"
FLAG_TX_FULL, FLAG_OVERRUN = 0x02, 0x08


def wire_s(frame: can.Message, bitrate: int) -> float:
    """Bus time of a classic frame (s): its bits with its own stuffing, then the interframe space (an 11-bit
    frame's stuffing is counted as if its id were the top of a 29-bit one: close enough for a bound)."""
    data = b"" if frame.is_remote_frame else bytes(frame.data)
    bits = frame_bits(len(data), worst=False)[0] - (20 if not frame.is_extended_id else 0)
    return (bits + stuff_bits(frame.arbitration_id if frame.is_extended_id else frame.arbitration_id << 18,
                              data)) / bitrate


def parse_frame(line: bytes) -> can.Message:
    """A ``t``/``T``/``r``/``R`` command as a frame (ValueError if malformed)."""
    kind, text = chr(line[0]), line[1:].decode("ascii")
    width = 8 if kind in "TR" else 3
    arbitration_id, dlc = int(text[:width], 16), int(text[width], 16)
    if dlc > 8 or arbitration_id >= (1 << (29 if width == 8 else 11)):
        raise ValueError(line)
    data = b"" if kind in "rR" else bytes.fromhex(text[width + 1:width + 1 + 2 * dlc])
    if len(data) != (0 if kind in "rR" else dlc):
        raise ValueError(line)
    return can.Message(arbitration_id=arbitration_id, is_extended_id=width == 8, is_remote_frame=kind in "rR",
                       dlc=dlc, data=data)


def format_frame(frame: can.Message, stamp_ms: int | None) -> bytes:
    head = ("R" if frame.is_remote_frame else "T") if frame.is_extended_id else ("r" if frame.is_remote_frame else "t")
    ident = f"{frame.arbitration_id:08X}" if frame.is_extended_id else f"{frame.arbitration_id:03X}"
    data = "" if frame.is_remote_frame else bytes(frame.data).hex().upper()
    stamp = "" if stamp_ms is None else f"{stamp_ms % 60000:04X}"
    return f"{head}{ident}{frame.dlc}{data}{stamp}\r".encode()


class Adapter:
    """The adapter's state: the serial side (pty master), the CAN side (``bus``), the queues and counters."""

    def __init__(self, master: int, bus: can.BusABC, args: argparse.Namespace):
        self.master, self.bus, self.args = master, bus, args
        self.bitrate = args.bitrate
        self.open = self.listen_only = self.timestamps = False
        self.flags = 0
        self.tx: collections.deque[tuple[can.Message, float]] = collections.deque()   # (frame, queued at)
        self.rx: collections.deque[bytes] = collections.deque()
        self.wire_free_s = 0.0                 # monotonic time the bus is free again
        self.busy_s = 0.0                      # bus time of every frame carried
        self.flight: can.Message | None = None     # the bench's frame on the bus now
        self.unsent = b""                      # for the bench, not yet taken by the serial side
        self.queued = 0                        # lines waiting for the serial side
        self.next_poll_s = 0.0
        self.echoes = NodeIdentity(())         # the frames it put on the bus, to know them when they come back
        self.pending = bytearray()
        self.t0 = time.monotonic()
        self.counters = collections.Counter()

    # ------------------------------------------------------------------ serial side
    def command(self, line: bytes) -> bytes:
        """The answer to one command line (without its ``\\r``)."""
        head = line[:1]
        if line in BITRATES:
            if self.open:
                return ERROR
            self.bitrate = BITRATES[line]
            return OK
        if head in (b"O", b"L"):
            if self.open:
                return ERROR
            self.open, self.listen_only = True, head == b"L"
            return OK
        if head == b"C":
            self.open = False
            self.tx.clear()
            return OK
        if head in (b"t", b"T", b"r", b"R"):
            return self.transmit(line)
        if line in (b"Z0", b"Z1"):
            self.timestamps = line == b"Z1"
            return OK
        if head == b"F":
            flags, self.flags = self.flags, 0
            return f"F{flags:02X}\r".encode()
        if head in (b"V", b"v"):
            return VERSION
        if head == b"N":
            return SERIAL_NUMBER
        if line:                                      # python-can sends an empty one after S (no data rate)
            self.counters["refused_commands"] += 1    # FD frames and data rates, unknown commands
        return ERROR

    def transmit(self, line: bytes) -> bytes:
        if not self.open or self.listen_only:
            self.counters["refused_closed"] += 1
            return ERROR
        try:
            frame = parse_frame(line)
        except (ValueError, IndexError):
            self.counters["refused_malformed"] += 1
            return ERROR
        if len(self.tx) >= self.args.tx_queue:
            self.flags |= FLAG_TX_FULL
            self.counters["dropped_tx_full"] += 1
            return ERROR
        self.tx.append((frame, time.monotonic()))
        return OK

    def read_serial(self) -> None:
        chunk = os.read(self.master, 65536)
        self.pending += chunk
        *lines, rest = self.pending.split(b"\r")
        self.pending = bytearray(rest)
        for line in lines:
            answer = self.command(bytes(line.strip(b"\n")))
            self.rx.append(answer)          # in order with the frames received, as the serial line carries them
            self.queued += 1

    def flush_serial(self, now: float) -> None:
        """One USB poll: what is queued for the bench goes to the serial side, as much as it takes."""
        if now < self.next_poll_s or not (self.rx or self.unsent):
            return
        self.next_poll_s = now + self.args.usb_poll_ms * 1e-3
        data = self.unsent + b"".join(self.rx)
        try:
            written = os.write(self.master, data)
        except BlockingIOError:             # the bench does not read: it all waits
            written = 0
        self.unsent, self.queued = data[written:], data.count(b"\r", written)
        self.rx.clear()

    # ------------------------------------------------------------------ CAN side
    def transmit_due(self, now: float) -> None:
        """Put the bench's queued frames on the bus as the bit rate lets them go: a frame reaches the
        other nodes when its last bit has been sent, after the frames before it."""
        while True:
            if self.flight is None:
                if not self.tx:
                    return
                frame, queued_s = self.tx.popleft()
                busy = wire_s(frame, self.bitrate)
                self.wire_free_s = max(queued_s, self.wire_free_s) + busy
                self.busy_s += busy
                self.flight = frame
            if self.wire_free_s > now:
                return
            self.bus.send(self.flight)
            self.echoes.sent(self.flight)
            self.counters["to_bus"] += 1
            self.flight = None

    def receive(self, now: float) -> None:
        """Frames from the other nodes on the bus, queued for the bench (its own are not echoed)."""
        while True:
            try:
                frame = self.bus.recv(0.0)
            except can.CanOperationError:
                self.counters["bad_datagrams"] += 1
                continue
            if frame is None:
                return
            if self.echoes.is_echo(frame):
                continue
            if frame.is_fd or len(frame.data) > 8 or frame.is_error_frame:
                self.counters["not_classic"] += 1             # a classic controller cannot take it
                continue
            busy = wire_s(frame, self.bitrate)
            self.wire_free_s = max(self.wire_free_s, now) + busy       # the bus carried it: it was busy
            self.busy_s += busy
            if not self.open:
                continue
            if self.queued >= self.args.rx_queue:
                self.flags |= FLAG_OVERRUN
                self.counters["dropped_overrun"] += 1
                continue
            stamp = int((now - self.t0) * 1000) if self.timestamps else None
            self.rx.append(format_frame(frame, stamp))
            self.queued += 1
            self.counters["from_bus"] += 1

    def stats(self) -> dict:
        elapsed = max(1e-9, time.monotonic() - self.t0)
        c = self.counters
        return {"bitrate": self.bitrate, "to_bus": c["to_bus"], "from_bus": c["from_bus"],
                "dropped_tx_full": c["dropped_tx_full"], "dropped_overrun": c["dropped_overrun"],
                "refused_closed": c["refused_closed"], "refused_commands": c["refused_commands"],
                "not_classic": c["not_classic"], "bad_datagrams": c["bad_datagrams"],
                "bus_load_pct": round(100 * self.busy_s / elapsed, 2), "elapsed_s": round(elapsed, 2)}


def serve(adapter: Adapter, stop: list) -> None:
    bus_fd = adapter.bus.fileno()
    while not stop:
        now = time.monotonic()
        waits = [0.05]
        if adapter.tx or adapter.flight is not None:
            waits.append(max(0.0, adapter.wire_free_s - now))
        if adapter.rx or adapter.unsent:
            waits.append(max(0.0, adapter.next_poll_s - now))
        try:
            ready, _, _ = select.select([adapter.master, bus_fd], [], [], min(waits))
        except InterruptedError:
            continue
        now = time.monotonic()
        frame_end = now + adapter.args.usb_poll_ms * 1e-3     # one USB frame: what comes meanwhile waits
        if adapter.master in ready:
            adapter.read_serial()
        if bus_fd in ready:
            adapter.receive(now)
        adapter.transmit_due(now)
        adapter.flush_serial(now)
        if ready and (pause := frame_end - time.monotonic()) > 0:
            time.sleep(pause)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m bench.hil.slcan_adapter", description=__doc__.splitlines()[0])
    p.add_argument("--bus", required=True, help="the virtual CAN bus: udp_multicast:[GROUP]:PORT,fd=false")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="bit rate until an S command sets one (bit/s)")
    p.add_argument("--usb-poll-ms", type=float, default=1.0, help="serial side: one batch per USB poll (ms)")
    p.add_argument("--tx-queue", type=int, default=64, help="frames the adapter holds for the bus")
    p.add_argument("--rx-queue", type=int, default=512, help="frames the adapter holds for the serial side")
    p.add_argument("--stats", help="write the counters to this JSON file at the end")
    p.add_argument("--link", help="also name the serial end by this symbolic link (as udev's /dev/serial/by-id)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        spec = BusSpec.parse(args.bus)
        if spec.carries_fd:
            raise ValueError(f"--bus {spec}: a classic CAN adapter needs a classic bus (add fd=false)")
        bus = open_bus(spec)
    except (ValueError, can.CanError, OSError) as exc:
        print(f"slcan_adapter: {exc}", file=sys.stderr)
        return 2
    stop: list = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    master, slave = os.openpty()
    tty.setraw(slave)                      # no echo, no line discipline: bytes as a USB CDC port passes them
    os.set_blocking(master, False)
    adapter = Adapter(master, bus, args)
    if args.link:
        os.symlink(os.ttyname(slave), args.link)
    print(os.ttyname(slave), flush=True)
    try:
        serve(adapter, stop)
    except OSError as exc:
        if exc.errno != errno.EIO:
            raise
    finally:
        if args.link:
            os.unlink(args.link)
        os.close(master)                   # unplugged: the bench's reads fail
        os.close(slave)
        bus.shutdown()
        text = json.dumps(adapter.stats())
        print(text, file=sys.stderr, flush=True)
        if args.stats:
            with open(args.stats, "w") as f:
                f.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
