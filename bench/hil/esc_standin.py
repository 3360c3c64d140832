"""A stand-in for real DroneCAN ESCs: ``python -m bench.hil.esc_standin --bus SPEC``.

A separate process that answers esc.RawCommand as real ESCs do, on the wall clock, with
its own python-can bus and stock dronecan framing (``dronecan.transport``), so that the
bench's real-ESC mode is tested through the real bus path and nothing of the bench's own
emulator (bench/devices) is involved.  Each ESC (node 20 + its thruster number, esc_index
= thruster - 1, as ``bench.canbus.ids`` says a real one must be configured):

* turns the RawCommand element of its index into a target rotor speed: a dead band
  (``--dead-band``, share of full scale), then ``--rpm-full-scale`` at full scale, linear in
  between (a T200 run on an ESC in open loop is close to linear in duty above its dead
  band); the rotor follows with a first-order lag of ``--lag-s``;
* stops the rotor when no RawCommand came for ``--command-timeout-s`` (an ESC's arming
  timeout);
* publishes esc.Status (rpm, voltage, current, temperature, error_count) at
  ``--status-hz`` and NodeStatus at 1 Hz, on absolute wall-clock deadlines.

Faults for tests: ``--index-offset`` (a misconfigured esc_index), ``--health error``
(NodeStatus health ERROR), ``--stop-after-s`` (the ESCs go silent, as a cut harness).
Stops on SIGINT or SIGTERM.  Buses: ``udp_multicast:[GROUP]:PORT`` (always hop_limit=0;
``,fd=false`` for classic frames) or ``socketcan:CHANNEL`` (classic unless ``,fd=true``).
"""
from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from typing import Sequence

import can
import dronecan
from dronecan.transport import Frame, Transfer, TransferManager

from bench.canbus import ids

D = ids.DataTypeId


def open_bus(spec: str) -> tuple[can.BusABC, bool]:
    """The bus of ``spec`` and whether it carries CAN FD frames."""
    head, _, options = spec.partition(",")
    opts = dict(o.split("=", 1) for o in options.split(",") if o)
    interface, _, channel = head.partition(":")
    if interface == "udp_multicast":
        group, _, port = channel.rpartition(":")
        fd = opts.get("fd", "true") != "false"
        return can.Bus(interface="udp_multicast", channel=group.strip("[]"), port=int(port), hop_limit=0,
                       fd=fd, receive_own_messages=False), fd
    if interface == "socketcan":
        fd = opts.get("fd", "false") == "true"
        return can.Bus(interface="socketcan", channel=channel, fd=fd), fd
    raise ValueError(f"--bus {spec!r}: expected udp_multicast:[GROUP]:PORT or socketcan:CHANNEL")


class StandinEsc:
    """One ESC: command in, rotor speed out on the wall clock (see the module docstring)."""

    def __init__(self, thruster: int, args: argparse.Namespace):
        self.node_id = 20 + thruster
        self.index = thruster - 1 + args.index_offset
        self.args = args
        self.target_rpm = 0.0
        self.rpm = 0.0
        self.last_command_s = -math.inf
        self.transfer_ids: dict[int, int] = {}

    def command(self, cmd: Sequence[int], now: float) -> None:
        if self.index >= len(cmd) or not 0 <= self.index:
            return
        unity = max(-1.0, min(1.0, cmd[self.index] / ids.RAW_COMMAND_FULL_SCALE))
        band = self.args.dead_band
        magnitude = 0.0 if abs(unity) <= band else (abs(unity) - band) / (1.0 - band)
        self.target_rpm = math.copysign(magnitude * self.args.rpm_full_scale, unity)
        self.last_command_s = now

    def step(self, now: float, dt: float) -> None:
        if now - self.last_command_s > self.args.command_timeout_s:
            self.target_rpm = 0.0
        self.rpm += (self.target_rpm - self.rpm) * (1.0 - math.exp(-dt / self.args.lag_s))

    def next_transfer_id(self, dtid: int) -> int:
        tid = self.transfer_ids.get(dtid, 0)
        self.transfer_ids[dtid] = (tid + 1) & 0x1F
        return tid


def send(bus: can.BusABC, fd: bool, esc: StandinEsc, payload, priority: int) -> None:
    dtid = dronecan.get_dronecan_data_type(payload).default_dtid
    transfer = Transfer(transfer_id=esc.next_transfer_id(dtid), source_node_id=esc.node_id, payload=payload,
                        transfer_priority=priority, canfd=fd)
    for frame in transfer.to_frames():
        bus.send(can.Message(arbitration_id=frame.message_id, is_extended_id=True, data=bytes(frame.bytes),
                             is_fd=fd, bitrate_switch=fd))


def raw_command(manager: TransferManager, msg: can.Message) -> list[int] | None:
    """The cmd array of an esc.RawCommand transfer completed by ``msg`` (None otherwise)."""
    if not msg.is_extended_id or (msg.arbitration_id >> 7) & 1:        # services are not for us
        return None
    if (msg.arbitration_id >> 8) & 0xFFFF != D.ESC_RAW_COMMAND:
        return None
    frames = manager.receive_frame(Frame(msg.arbitration_id, msg.data, canfd=msg.is_fd))
    if not frames:
        return None
    transfer = Transfer()
    transfer.data_type_id, transfer.service_not_message = int(D.ESC_RAW_COMMAND), False
    try:
        transfer.from_frames(frames)
    except Exception:          # a broken transfer is dropped, as an ESC drops it
        return None
    return [int(c) for c in transfer.payload.cmd]


def run(args: argparse.Namespace) -> int:
    bus, fd = open_bus(args.bus)
    escs = [StandinEsc(t, args) for t in args.thrusters]
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))
    manager = TransferManager()
    health = {"ok": 0, "warning": 1, "error": 2, "critical": 3}[args.health]
    start = time.monotonic()
    period = 1.0 / args.status_hz
    next_status, next_node_status, last = start, start, start
    try:
        while not stop:
            now = time.monotonic()
            if args.stop_after_s is not None and now - start > args.stop_after_s:
                time.sleep(0.05)           # silent: the process lives on, the ESCs say nothing
                continue
            timeout = max(0.0, min(next_status, next_node_status) - now)
            msg = bus.recv(timeout)
            now = time.monotonic()
            if msg is not None:
                cmd = raw_command(manager, msg)
                if cmd is not None:
                    for esc in escs:
                        esc.command(cmd, now)
            for esc in escs:
                esc.step(now, now - last)
            last = now
            if now >= next_status:
                next_status += period * max(1, math.floor((now - next_status) / period) + 1)  # absolute, no burst
                for esc in escs:
                    current = 0.8e-6 * esc.rpm * esc.rpm
                    send(bus, fd, esc, dronecan.uavcan.equipment.esc.Status(
                        error_count=0, voltage=16.0 - 0.05 * current, current=current, temperature=300.0,
                        rpm=int(round(esc.rpm)), power_rating_pct=min(127, int(abs(esc.rpm) / 36)),
                        esc_index=max(0, min(31, esc.index))), ids.PRIORITY_MEDIUM)
            if now >= next_node_status:
                next_node_status += 1.0
                for esc in escs:
                    send(bus, fd, esc, dronecan.uavcan.protocol.NodeStatus(
                        uptime_sec=int(now - start), health=health, mode=0), ids.PRIORITY_LOW)
    finally:
        bus.shutdown()
    return 0


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m bench.hil.esc_standin", description=__doc__.splitlines()[0])
    p.add_argument("--bus", required=True, help="udp_multicast:[GROUP]:PORT[,fd=false] or socketcan:CHANNEL[,fd=true]")
    p.add_argument("--thrusters", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2, 3, 4],
                   help="thrusters to stand in for (1-4), e.g. 2 or 1,3 (default all)")
    p.add_argument("--status-hz", type=float, default=50.0, help="esc.Status rate per ESC (Hz)")
    p.add_argument("--rpm-full-scale", type=float, default=3500.0, help="rotor speed at full command (rpm)")
    p.add_argument("--dead-band", type=float, default=0.03, help="dead band, share of full scale")
    p.add_argument("--lag-s", type=float, default=0.1, help="rotor time constant (s)")
    p.add_argument("--command-timeout-s", type=float, default=0.5, help="stop when no command for this long (s)")
    p.add_argument("--index-offset", type=int, default=0, help="misconfigure esc_index by this much (tests)")
    p.add_argument("--health", choices=("ok", "warning", "error", "critical"), default="ok")
    p.add_argument("--stop-after-s", type=float, default=None, help="go silent after this many s (tests)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        return run(args)
    except (ValueError, can.CanError, OSError) as exc:
        print(f"esc_standin: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
