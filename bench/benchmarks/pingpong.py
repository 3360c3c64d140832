"""The floor of a lockstep step: bare python-can ping-pong on the default kind of bus, nothing of the bench.

Per step the ``A`` side sends ``frames`` CAN FD frames of 64 bytes (the last one is the "sample")
and waits for the one 8-byte frame the ``B`` side sends back once it has read the sample: what a
bench step must pay at least for its sensor frames out and the controller's answer back, on
python-can's ``udp_multicast`` (hop limit 0, an ff11::/16 group) in two processes.

Run as a file, never as a module of the package (it imports only python-can)::

    python pingpong.py B GROUP PORT &            # answers until the end frame, or 10 s of silence
    python pingpong.py A GROUP PORT STEPS FRAMES  # prints {"steps": .., "seconds": .., "cpu_s": ..}

:func:`measure` (``bench benchmark step``) starts both and returns the seconds per step (wall clock,
and the ``A`` side's CPU time: what the bench process's CPU time per step compares with).
"""
from __future__ import annotations

import json
import os
import socket
import struct
import subprocess
import sys
import time

SAMPLE, OTHER, ANSWER, END = 0x100, 0x101, 0x200, 0x1FF
SILENCE_S = 10.0
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


def _bus(group: str, port: int):
    """python-can's udp_multicast bus, its socket swapped for one bound to the group on the interface
    that loops it back (as the bench's own bus does): nothing from another host reaches it."""
    import can

    bus = can.Bus(interface="udp_multicast", channel=group, port=port, hop_limit=0, fd=True)
    fd = bus.fileno()
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as sock:
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)        # python-can's recvmsg expects them
        index = _loopback_index(group)
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_IF, index)
        sock.bind((group, port, 0, index))
        sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP,
                        socket.inet_pton(socket.AF_INET6, group) + struct.pack("@I", index))
        os.dup2(sock.fileno(), fd, inheritable=False)
    return bus


def _loopback_index(group: str) -> int:
    """The interface on which the kernel loops ``group`` back (an empty datagram to a probe's port)."""
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as probe:
        probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_MULTICAST_HOPS, 0)
        probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_RECVPKTINFO, 1)
        probe.bind(("::", 0))
        probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_JOIN_GROUP,
                         socket.inet_pton(socket.AF_INET6, group) + struct.pack("@I", 0))
        probe.settimeout(1.0)
        probe.sendto(b"", (group, probe.getsockname()[1]))
        _, ancillary, _, _ = probe.recvmsg(1, socket.CMSG_SPACE(20))
        return next(struct.unpack_from("@I", data, 16)[0] for level, kind, data in ancillary
                    if (level, kind) == (socket.IPPROTO_IPV6, socket.IPV6_PKTINFO))


def _message(arbitration_id: int, size: int):
    import can

    return can.Message(arbitration_id=arbitration_id, data=bytes(size), is_extended_id=True, is_fd=True,
                       bitrate_switch=True)


def answer(group: str, port: int) -> None:
    """The ``B`` side: one frame back for each sample, until the end frame or ``SILENCE_S`` of nothing."""
    bus = _bus(group, port)
    try:
        print("ready", flush=True)
        while (msg := bus.recv(SILENCE_S)) is not None and msg.arbitration_id != END:
            if msg.arbitration_id == SAMPLE:
                bus.send(_message(ANSWER, 8))
    finally:
        bus.shutdown()


def lead(group: str, port: int, steps: int, frames: int) -> tuple[float, float]:
    """The ``A`` side: ``steps`` lockstep steps; the wall-clock seconds they took and this process's CPU time."""
    bus = _bus(group, port)
    try:
        others = [_message(OTHER + j, 64) for j in range(frames - 1)]
        sample = _message(SAMPLE, 64)
        t0, cpu0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            for msg in others:
                bus.send(msg)
            bus.send(sample)
            while True:
                msg = bus.recv(2.0)
                if msg is None:
                    raise RuntimeError("ping-pong: no answer within 2 s")
                if msg.arbitration_id == ANSWER:
                    break
        seconds, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        bus.send(_message(END, 1))
        return seconds, cpu
    finally:
        bus.shutdown()


def _free_port() -> int:
    with socket.socket(socket.AF_INET6, socket.SOCK_DGRAM) as sock:
        sock.bind(("::1", 0))
        return sock.getsockname()[1]


def measure(steps: int = 2000, frames: int = 3, group: str = "ff11::5050:1") -> tuple[float, float]:
    """Seconds per lockstep step of the ping-pong (two fresh processes, a free port), wall clock and
    the ``A`` side's CPU time."""
    port = str(_free_port())
    b = subprocess.Popen([sys.executable, __file__, "B", group, port], stdout=subprocess.PIPE, text=True)
    try:
        if b.stdout.readline().strip() != "ready":
            raise RuntimeError("ping-pong: the answering process did not start")
        out = subprocess.run([sys.executable, __file__, "A", group, port, str(steps), str(frames)],
                             capture_output=True, text=True, timeout=120, check=True).stdout
        figures = json.loads(out)
        return figures["seconds"] / steps, figures["cpu_s"] / steps
    finally:
        try:
            b.wait(SILENCE_S + 5)
        except subprocess.TimeoutExpired:
            b.kill()
            b.wait()


if __name__ == "__main__":
    role, group_arg, port_arg = sys.argv[1], sys.argv[2], int(sys.argv[3])
    if role == "B":
        answer(group_arg, port_arg)
    else:
        n = int(sys.argv[4])
        wall_s, cpu_s = lead(group_arg, port_arg, n, int(sys.argv[5]))
        print(json.dumps({"steps": n, "seconds": wall_s, "cpu_s": cpu_s}))
