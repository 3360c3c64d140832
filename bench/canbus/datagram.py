"""The default bus's datagrams, read and written as python-can's ``udp_multicast`` does, in fewer layers.

On ``udp_multicast`` a frame is one datagram: python-can's msgpack form of the
:class:`can.Message` (``can.interfaces.udp_multicast.utils``).  Every node gets
its own frames back (hop limit 0, the kernel loops them to every socket of the
group), and a node that knows the bytes it sent can tell its own echo from the
datagram alone: the same bytes, in the order sent.  :class:`DatagramLink` works on
the bus's own socket (python-can's, which python-can closes when the bus shuts down, and
which its bus keeps using) with python-can's encoding, and

* :meth:`send` packs a frame once, sends it and returns the datagram (what its echo will be);
* :meth:`recv` reads the next datagram, hands it to ``skip`` first (an echo is recognised by
  its bytes and never decoded), and decodes the others as python-can does (its time stamp,
  ``check=True``; a datagram that does not decode raises :class:`can.CanOperationError`
  with the decoder's error as its cause, as python-can's recv does); it reads without
  ``select`` while datagrams are waiting, and waits in ``select`` (after the spin of
  :mod:`bench.canbus.wait`, if one is set) only when the socket is empty.

What is received and in which order is python-can's: only the layers between the socket
and the caller are fewer.  :func:`link_for` gives a link for a bus that is a local
udp_multicast bus on Linux, None for any other (those keep python-can's own calls).
"""
from __future__ import annotations

import ipaddress
import select
import socket
import struct
import sys
import time
from typing import Callable

import can
from can.interfaces.udp_multicast.utils import pack_message, unpack_message

from .bus import carries_fd
from .wait import spin_from_env

_TIMESTAMP = struct.Struct("@ll")          # struct timespec of SO_TIMESTAMPNS (python-can reads it so)
_ANCILLARY = socket.CMSG_SPACE(_TIMESTAMP.size)
_MAX_DATAGRAM = 4096                       # python-can's max_buffer
_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


class DatagramLink:
    """Send and receive the frames of one udp_multicast bus on its socket (see the module docstring)."""

    def __init__(self, sock: socket.socket, group: str, port: int, fd_frames: bool, spin_s: float | None = None):
        self.sock = sock                          # python-can's: it closes it when the bus shuts down
        self.destination = (group, port)
        self.fd_frames = fd_frames
        self.spin_s = spin_from_env() if spin_s is None else spin_s

    def send(self, frame: can.Message) -> bytes:
        """Send ``frame``; the datagram that went out."""
        if frame.is_fd and not self.fd_frames:
            raise can.CanOperationError("cannot send FD message over bus with CAN FD disabled")
        data = pack_message(frame)
        try:
            if self.sock.sendto(data, self.destination) < len(data):
                raise can.CanTimeoutError()
        except OSError as exc:
            raise can.CanOperationError("failed to send via socket") from exc
        return data

    def recv(self, timeout: float | None, skip: Callable[[bytes], bool] | None = None) -> can.Message | None:
        """The next frame whose datagram ``skip`` does not take, None after ``timeout`` s of wall
        clock (0: poll, None: wait for ever)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            datagram = self._read(deadline)
            if datagram is None:
                return None
            data, ancillary = datagram
            if skip is not None and skip(data):
                continue
            try:
                if len(ancillary) != 1:
                    raise ValueError("expected one time stamp with the datagram")
                seconds, nanoseconds = _TIMESTAMP.unpack(ancillary[0][2])
                msg = unpack_message(data, replace={"timestamp": seconds + nanoseconds * 1e-9}, check=True)
            except Exception as exc:
                raise can.CanOperationError("could not unpack received message") from exc
            if msg.is_fd and not self.fd_frames:
                continue                                  # python-can drops FD frames on a classic bus
            return msg

    def _read(self, deadline: float | None):
        """One datagram (data, ancillary), without waiting while there is one; None at the deadline."""
        sock, spin_until = self.sock, None
        while True:
            try:
                data, ancillary, _, _ = sock.recvmsg(_MAX_DATAGRAM, _ANCILLARY, socket.MSG_DONTWAIT)
                return data, ancillary
            except (BlockingIOError, InterruptedError):
                pass
            except OSError as exc:
                raise can.CanOperationError(f"Failed to receive: {exc}") from exc
            now = time.monotonic()
            remaining = None if deadline is None else deadline - now
            if remaining is not None and remaining <= 0.0:
                return None
            if self.spin_s > 0.0:
                spin_until = now + self.spin_s if spin_until is None else spin_until
                if now < spin_until:
                    continue
            try:
                select.select([sock], [], [], remaining)
            except OSError as exc:
                raise can.CanOperationError(f"Failed to wait for IP/UDP socket: {exc}") from exc


def link_for(bus: can.BusABC) -> DatagramLink | None:
    """A :class:`DatagramLink` for ``bus`` when it is python-can's udp_multicast bus on a socket
    the bench made (Linux: bound to its multicast group, time-stamped datagrams, see
    :func:`bench.canbus.bus.open_bus`); None for any other bus, which keeps python-can's calls."""
    sock = getattr(getattr(bus, "_multicast", None), "_socket", None)     # python-can's socket, its lifetime
    if not isinstance(sock, socket.socket) or sock.family != socket.AF_INET6 or not sys.platform.startswith("linux"):
        return None
    try:
        if not sock.getsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS):
            return None
        group, port = sock.getsockname()[:2]
    except OSError:
        return None
    group = group.partition("%")[0]
    if not ipaddress.ip_address(group).is_multicast:
        return None                                   # python-can's own socket ([::]:port): its own calls
    return DatagramLink(sock, group, port, carries_fd(bus))
