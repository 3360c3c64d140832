"""How one step meets the controller: the exchange strategies of the master loop.

Each step the master publishes y(t_k), then hands :meth:`exchange` the step of the plant over
[t_k, t_k+1] (``advance``); the strategy decides what comes first and what is waited for:

* :class:`LockstepExchange`: wait for the controller's answers owed for what went out
  (:mod:`bench.cosim.lockstep`), then step the plant (Gauss-Seidel);
* :class:`AheadExchange`: step the plant while the controller works on y(t_k), then wait
  (a Jacobi step, exact for the thrust: see :func:`steps_ahead`);
* :class:`RealtimeExchange`: wait for nothing; handle what arrived (a RawCommand beyond the
  answers owed is a node-id conflict: :meth:`Lockstep.paced`), check the watch on real hardware
  and the controller (:class:`bench.hil.watch.Watch`), then step the plant.

Every transfer that arrives goes to ``deliver(transfer, t)`` (the restbus).  The wall clock is
read here only to count how long the lockstep waited (``lockstep_wait_wall_s``).
"""
from __future__ import annotations

import time
from typing import Callable, TypeVar

from ..devices.esc import EscModel
from ..hil.watch import Watch
from .lockstep import Lockstep

T = TypeVar("T")
Deliver = Callable[[object, float], object]


def drain(port, deliver: Deliver, t: float, watch: Watch | None = None, until_s: float | None = None) -> None:
    """Everything the port has now goes to ``deliver`` (and, in real time, is seen by ``watch``); with
    ``until_s`` (``time.monotonic``), not past it: traffic faster than the bench reads it (a serial adapter)
    waits for the next step instead of holding this one."""
    while (until_s is None or time.monotonic() < until_s) and (transfer := port.receive(0.0)) is not None:
        deliver(transfer, t)
        if watch is not None:
            watch.saw(transfer)


class LockstepExchange:
    """The answers owed, then the plant; a step without a sample drains what arrived (no answer is due)."""

    def __init__(self, lockstep: Lockstep, port, deliver: Deliver, controller):
        self.lockstep, self.port, self.deliver, self.controller = lockstep, port, deliver, controller
        self._unowed = lockstep.unowed(deliver)
        self.waited_s = 0.0                 # wall-clock s spent waiting for the controller

    def exchange(self, t: float, advance: Callable[[], T]) -> T:
        self._answers(t)
        return advance()

    def _answers(self, t: float) -> None:
        sampled = self.lockstep.owed()                  # RawCommands the controller owes (its contract)
        if sampled:
            wait0 = time.perf_counter()
            for _ in range(sampled):
                self.lockstep.await_answer(self.port, self.deliver, self.controller, t)
            self.waited_s += time.perf_counter() - wait0
            self.lockstep.settle(self.port, self.deliver, t)     # a bus without echoes: before the next sample
        else:
            drain(self.port, self._unowed, t)


class AheadExchange(LockstepExchange):
    """The plant over [t_k, t_k+1] while the controller answers y(t_k), then the answers owed."""

    def exchange(self, t: float, advance: Callable[[], T]) -> T:
        following = advance()
        self._answers(t)
        return following


class RealtimeExchange:
    """Paced by the wall clock: what arrived is handled, the watch checked, then the plant steps."""

    waited_s = 0.0                          # nothing is waited for

    def __init__(self, lockstep: Lockstep, port, deliver: Deliver, watch: Watch, step_s: float):
        self.lockstep, self.port, self.deliver, self.watch = lockstep, port, deliver, watch
        self.step_s = step_s

    def exchange(self, t: float, advance: Callable[[], T]) -> T:
        # each RawCommand takes one of the answers owed so far: one beyond them is a node-id conflict;
        # reading takes at most one step of wall clock
        drain(self.port, self.lockstep.paced(self.deliver), t, self.watch, time.monotonic() + self.step_s)
        self.watch.check(t)                             # before the plant steps on what the ESCs last said
        return advance()


def steps_ahead(rotors, h_s: float) -> bool:
    """True when the plant can step over [t_k, t_k+1] while the controller works on y(t_k).

    The thrust cannot answer a RawCommand within a step: the ESCs act on it ``dead_time`` s
    after it arrives (20 ms, two steps of 10 ms), so rotor speeds over [t_k, t_k+1] follow
    from commands the bench already has.  What the answer could change at once acts from
    t_k+1 instead (a Jacobi step, one step of latency): a gripper command, and the reset of
    the ESC's command timeout.  With a dead time shorter than the step or with real ESCs
    (``rotors`` not all models), the plant steps after the answer (Gauss-Seidel); in real
    time nothing is waited for (:class:`RealtimeExchange`).
    """
    return all(isinstance(esc, EscModel) and esc.params["dead_time"] >= h_s - 1e-9 for esc in rotors)
