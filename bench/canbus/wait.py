"""Waiting for a frame: poll briefly before sleeping in the kernel.

A process blocked in ``select`` needs tens of microseconds to wake up when a
datagram arrives (about 60 us per hand-over on a 2-core VM: a one-frame
round trip between two processes takes 149 us blocking, 22-26 us polling).  In lockstep the bench and the controller hand the
bus back and forth twice per 10 ms step, so those wake-ups, not the frames,
bound the speed.  :func:`recv` first polls the bus (``recv(0)``) for up to
``spin_s`` of wall-clock time, then blocks for what is left of ``timeout``.
Only the I/O wait changes: what is received, and in which order, does not.

The spin pays only while the peer has a core of its own.  With more runnable
processes than cores (a sweep of several runs on a small machine) the spinning
side takes the CPU its peer needs to answer, and every run slows down to a
fraction of real time.  Whoever starts more runs than the machine has cores
for sets :data:`SPIN_ENV` (seconds, ``0`` turns the spin off) in the
environment of the run: the bench and its controller process (which inherits
the environment) both read it.  Unset, the spin is :data:`DEFAULT_SPIN_S`.
"""
from __future__ import annotations

import os
import time

import can

#: Poll for this long before blocking (s of wall clock).
DEFAULT_SPIN_S = 0.002
#: Environment variable that overrides :data:`DEFAULT_SPIN_S` (s; 0 disables the spin).
SPIN_ENV = "UDROBOT_BENCH_SPIN_S"


def spin_policy_s() -> float:
    """The spin of this process: :data:`SPIN_ENV` if set (a number >= 0), else :data:`DEFAULT_SPIN_S`."""
    text = os.environ.get(SPIN_ENV)
    if not text:
        return DEFAULT_SPIN_S
    try:
        value = float(text)
    except ValueError:
        return DEFAULT_SPIN_S
    return value if value >= 0.0 else DEFAULT_SPIN_S


def recv(bus: can.BusABC, timeout: float | None, spin_s: float | None = None) -> can.Message | None:
    """``bus.recv(timeout)``, busy-polling for up to ``spin_s`` first (``timeout=0`` just polls).

    ``spin_s=None``: the process's policy, :func:`spin_policy_s`.
    """
    msg = bus.recv(0.0)
    if msg is not None or timeout == 0.0:
        return msg
    if spin_s is None:
        spin_s = spin_policy_s()
    if spin_s <= 0.0:
        return bus.recv(timeout)
    start = time.perf_counter()
    spin_s = spin_s if timeout is None else min(spin_s, timeout)
    while (elapsed := time.perf_counter() - start) < spin_s:
        msg = bus.recv(0.0)
        if msg is not None:
            return msg
    return bus.recv(None if timeout is None else max(0.0, timeout - elapsed))
