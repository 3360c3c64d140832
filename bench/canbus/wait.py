"""Waiting for a frame: poll briefly before sleeping in the kernel, while polling pays.

A process blocked in ``select`` needs tens of microseconds to wake up when a
datagram arrives (about 60 us per hand-over on a 2-core VM: a one-frame
round trip between two processes takes 149 us blocking, 22-26 us polling).
In lockstep the bench and the controller hand the bus back and forth twice
per 10 ms step, so those wake-ups, not the frames,
bound the speed.  :func:`recv` first polls the bus (``recv(0)``) for up to
``spin_s`` of wall-clock time, then blocks for what is left of ``timeout``.
Only the I/O wait changes: what is received, and in which order, does not.

The spin pays only while the peer has a core of its own.  With more runnable
processes than cores (several runs on a small machine, or other work) the
spinning side takes the CPU its peer needs to answer, and every run slows down
to a fraction of real time.  So each bus keeps a :class:`SpinBudget`: a spin
during which the process was descheduled (two polls more than
:data:`PREEMPTED_GAP_S` apart: a poll takes microseconds) means that the
machine has no core to spare, and the next waits on that bus block at once, for
twice as many waits each time it happens again (up to :data:`MAX_BACKOFF`);
a spin that ran undisturbed halves the pause.  :data:`SPIN_ENV` in the
environment (seconds; ``0``: never spin) fixes the spin instead, for this
process and the controller process it starts.

:func:`recv_counted` is :func:`recv` for a bus anyone on the machine can write
to: a datagram python-can cannot turn into a frame is counted and skipped.
"""
from __future__ import annotations

import collections
import logging
import os
import time
import weakref
from dataclasses import dataclass

import can

log = logging.getLogger(__name__)
#: ``errors`` key of :func:`recv_counted`: a datagram that is not a python-can frame.
BAD_DATAGRAM = "bad_datagram"

#: Poll for this long before blocking (s of wall clock).
DEFAULT_SPIN_S = 0.002
#: Environment variable that fixes the spin (s; 0 disables it); unset, the spin adapts.
SPIN_ENV = "UDROBOT_BENCH_SPIN_S"
#: Two polls of one spin this far apart (s of wall clock): the process was descheduled meanwhile.
PREEMPTED_GAP_S = 0.0005
#: Waits without a spin after a preempted spin: at first, and at most.
MIN_BACKOFF, MAX_BACKOFF = 8, 2048


@dataclass
class SpinBudget:
    """Whether the next wait on a bus spins, from how the last spins went."""

    spin_s: float = DEFAULT_SPIN_S
    skip: int = 0                     # waits left that block at once
    backoff: int = MIN_BACKOFF        # the next pause, in waits

    def next_spin_s(self) -> float:
        if self.skip:
            self.skip -= 1
            return 0.0
        return self.spin_s

    def observe(self, preempted: bool) -> None:
        if preempted:
            self.skip, self.backoff = self.backoff, min(2 * self.backoff, MAX_BACKOFF)
        else:
            self.backoff = max(MIN_BACKOFF, self.backoff // 2)


_budgets: "weakref.WeakKeyDictionary[can.BusABC, SpinBudget]" = weakref.WeakKeyDictionary()


def fixed_spin_s() -> float | None:
    """The spin that :data:`SPIN_ENV` fixes (a number >= 0), or None: adapt."""
    text = os.environ.get(SPIN_ENV)
    try:
        value = float(text) if text else -1.0
    except ValueError:
        value = -1.0
    return value if value >= 0.0 else None


def budget(bus: can.BusABC) -> SpinBudget:
    """The spin budget of ``bus`` (made on first use; it goes with the bus)."""
    b = _budgets.get(bus)
    if b is None:
        b = _budgets[bus] = SpinBudget()
    return b


def recv(bus: can.BusABC, timeout: float | None, spin_s: float | None = None) -> can.Message | None:
    """``bus.recv(timeout)``, busy-polling for up to ``spin_s`` first (``timeout=0`` just polls).

    ``spin_s=None``: :data:`SPIN_ENV` if set, else the bus's :class:`SpinBudget`.
    """
    msg = bus.recv(0.0)
    if msg is not None or timeout == 0.0:
        return msg
    adaptive = None
    if spin_s is None:
        spin_s = fixed_spin_s()
        if spin_s is None:
            adaptive = budget(bus)
            spin_s = adaptive.next_spin_s()
    if spin_s <= 0.0:
        return bus.recv(timeout)
    start = last = time.perf_counter()
    spin_s = spin_s if timeout is None else min(spin_s, timeout)
    gap = 0.0
    msg = None
    while (now := time.perf_counter()) - start < spin_s:
        gap, last = max(gap, now - last), now
        msg = bus.recv(0.0)
        if msg is not None:
            break
    if adaptive is not None:
        adaptive.observe(max(gap, time.perf_counter() - last) > PREEMPTED_GAP_S)
    if msg is not None:
        return msg
    return bus.recv(None if timeout is None else max(0.0, timeout - (time.perf_counter() - start)))


def recv_counted(bus: can.BusABC, timeout: float | None, errors: collections.Counter,
                 spin_s: float | None = None) -> can.Message | None:
    """:func:`recv`, but a datagram the interface cannot turn into a frame (udp_multicast, hop_limit=0:
    "could not unpack received message") is counted in ``errors[BAD_DATAGRAM]``, logged
    once and skipped: the bus goes on.  Other bus errors are raised."""
    deadline = None if not timeout else time.monotonic() + timeout
    remaining = timeout
    while True:
        try:
            return recv(bus, remaining, spin_s)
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
