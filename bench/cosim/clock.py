"""The run's one simulated clock: t_k = k h (s), set by the master, read by everyone else.

The master ticks it at the start of each communication step; the port stamps frames with it,
the CAN log and the fault injector's watch on the controller read it, the pilot sees it in its
view.  Simulated time is k h, never accumulated.  In real time (``--realtime``, ``--real-esc``)
a tick waits for the step's wall-clock deadline (:class:`bench.hil.watch.Pacer`): the one place
the wall clock reaches the loop.
"""
from __future__ import annotations


class SimClock:
    """``clock()`` (or ``clock.t``): the simulated time of the step under way (s)."""

    def __init__(self, h_s: float, pacer=None):
        self.h_s = h_s
        self.pacer = pacer              # real time: a bench.hil.watch.Pacer; None: as fast as it goes
        self.k = 0
        self.t = 0.0

    def tick(self, k: int) -> float:
        """Step ``k`` begins: t = k h (real time: once its wall-clock deadline has come)."""
        self.k, self.t = k, k * self.h_s
        if self.pacer is not None:
            self.pacer.wait(self.t)
        return self.t

    def __call__(self) -> float:
        return self.t
