"""Waiting for a frame: poll briefly before sleeping in the kernel.

A process blocked in ``select`` needs tens of microseconds to wake up when a
datagram arrives (about 60 us per hand-over on a 2-core VM: a one-frame
round trip between two processes takes 149 us blocking, 22-26 us polling).  In lockstep the bench and the controller hand the
bus back and forth twice per 10 ms step, so those wake-ups, not the frames,
bound the speed.  :func:`recv` first polls the bus (``recv(0)``) for up to
``spin_s`` of wall-clock time, then blocks for what is left of ``timeout``.
Only the I/O wait changes: what is received, and in which order, does not.
"""
from __future__ import annotations

import time

import can

#: Poll for this long before blocking (s of wall clock).
DEFAULT_SPIN_S = 0.002


def recv(bus: can.BusABC, timeout: float | None, spin_s: float = DEFAULT_SPIN_S) -> can.Message | None:
    """``bus.recv(timeout)``, busy-polling for up to ``spin_s`` first (``timeout=0`` just polls)."""
    msg = bus.recv(0.0)
    if msg is not None or timeout == 0.0:
        return msg
    if spin_s <= 0.0:
        return bus.recv(timeout)
    start = time.perf_counter()
    spin_s = spin_s if timeout is None else min(spin_s, timeout)
    while (elapsed := time.perf_counter() - start) < spin_s:
        msg = bus.recv(0.0)
        if msg is not None:
            return msg
    return bus.recv(None if timeout is None else max(0.0, timeout - elapsed))
