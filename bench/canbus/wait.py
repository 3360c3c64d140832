"""Waiting for a frame: sleep in the kernel, or poll first where a core is to spare.

A process blocked in ``select`` needs tens of microseconds to wake up when a
datagram arrives (about 60 us per hand-over on a 2-core VM: a one-frame
round trip between two processes takes 149 us blocking, 22-26 us polling).
In lockstep the bench and the controller hand the bus back and forth twice
per 10 ms step, so those wake-ups, not the frames, bound the speed of one run
that has the machine to itself.  :func:`recv` can first poll the bus
(``recv(0)``) for up to ``spin_s`` of wall-clock time, then block for what is
left of ``timeout``.  Only the I/O wait changes: what is received, and in which
order, does not.

**The default is not to spin**: blocking is within a few per cent of polling for
one run alone on an idle machine, and several times as fast for runs that share
the cores, where the polling side takes the CPU its peer needs to answer
(``bench benchmark sweep`` measures both ways).  :data:`SPIN_ENV` in the
environment (seconds) sets a spin for this process and the controller process
it starts, for a run that has cores to spare and wants the lowest latency.

:func:`recv_counted` is :func:`recv` for a bus anyone on the machine can write
to: a datagram python-can cannot turn into a frame is counted and skipped.
"""
from __future__ import annotations

import collections
import logging
import os
import time

import can

from .bus import serial_pending

log = logging.getLogger(__name__)
#: ``errors`` key of :func:`recv_counted`: a datagram that is not a python-can frame.
BAD_DATAGRAM = "bad_datagram"

#: A spin worth trying where a core is to spare (s of wall clock): ``UDROBOT_BENCH_SPIN_S=0.002``.
SUGGESTED_SPIN_S = 0.002
#: Environment variable that sets the spin (s; unset or 0: no spin, the default).
SPIN_ENV = "UDROBOT_BENCH_SPIN_S"


def spin_from_env() -> float:
    """The spin :data:`SPIN_ENV` sets (s, a number >= 0; unset or not such a number: 0, no spin)."""
    text = os.environ.get(SPIN_ENV)
    try:
        value = float(text) if text else 0.0
    except ValueError:
        value = -1.0
    if not value >= 0.0:
        log.warning("%s=%r is not a number of seconds >= 0: no spin", SPIN_ENV, text)
        return 0.0
    return value


def recv(bus: can.BusABC, timeout: float | None, spin_s: float | None = None) -> can.Message | None:
    """``bus.recv(timeout)``, busy-polling for up to ``spin_s`` first (``timeout=0`` just polls).

    ``spin_s=None``: what :data:`SPIN_ENV` sets (no spin unless it is set).
    """
    msg = bus.recv(0.0)
    if msg is not None:
        return msg
    if timeout == 0.0:
        while msg is None and serial_pending(bus):      # slcan: an acknowledgement line reads as no frame
            msg = bus.recv(0.0)
        return msg
    if spin_s is None:
        spin_s = spin_from_env()
    if spin_s <= 0.0:
        return bus.recv(timeout)
    start = time.perf_counter()
    spin_s = spin_s if timeout is None else min(spin_s, timeout)
    while time.perf_counter() - start < spin_s:
        msg = bus.recv(0.0)
        if msg is not None:
            return msg
    return bus.recv(None if timeout is None else max(0.0, timeout - (time.perf_counter() - start)))


def recv_counted(bus: can.BusABC, timeout: float | None, errors: collections.Counter,
                 spin_s: float | None = None, link=None, skip=None) -> can.Message | None:
    """:func:`recv`, but a datagram the interface cannot turn into a frame (udp_multicast, hop_limit=0:
    "could not unpack received message") is counted in ``errors[BAD_DATAGRAM]``, logged
    once and skipped: the bus goes on.  Other bus errors are raised.  With ``link`` (a
    :class:`bench.canbus.datagram.DatagramLink` on the bus), ``link.recv(timeout, skip)`` reads instead."""
    deadline = None if not timeout else time.monotonic() + timeout
    remaining = timeout
    while True:
        try:
            return recv(bus, remaining, spin_s) if link is None else link.recv(remaining, skip)
        except can.CanOperationError as exc:
            if not _unreadable_datagram(exc):
                raise
            errors[BAD_DATAGRAM] += 1
            if errors[BAD_DATAGRAM] == 1:
                log.warning("skipped a datagram that is not a CAN frame (%s: %r); counting them as %r",
                            exc, exc.__cause__, BAD_DATAGRAM)
        if deadline is not None:
            remaining = max(0.0, deadline - time.monotonic())


def _unreadable_datagram(exc: can.CanOperationError) -> bool:
    """python-can read a datagram and could not decode it (the cause is the decoder's error,
    not an OSError of the socket): the datagram is gone, the socket is fine."""
    return exc.__cause__ is not None and not isinstance(exc.__cause__, OSError)
