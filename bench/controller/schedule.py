"""When the controller sends its slower messages, on simulated time."""
from __future__ import annotations

import math


class Periodic:
    """True once per ``period_s`` of simulated time (s); the first call is due."""

    def __init__(self, period_s: float):
        if not period_s > 0.0:
            raise ValueError(f"period_s={period_s!r}: expected > 0 s")
        self.period_s = period_s
        self._next_s: float | None = None

    def due(self, t_s: float) -> bool:
        if self._next_s is not None and t_s < self._next_s - 1e-9:
            return False
        # next deadline on the grid of the first call, so that rates do not drift
        if self._next_s is None:
            self._next_s = t_s
        # whole periods passed (one in the steady case); at once, so that a jump in time costs nothing
        periods = math.floor((t_s + 1e-9 - self._next_s) / self.period_s) + 1
        self._next_s += self.period_s if periods == 1 else periods * self.period_s
        return True


class OnChange:
    """A value to send when it changes and again every ``repeat_s`` of simulated time."""

    def __init__(self, repeat_s: float = 1.0):
        self._repeat = Periodic(repeat_s)
        self._sent = None

    def due(self, t_s: float, value) -> bool:
        if value is None:
            return False
        if value != self._sent:
            self._sent = value
            self._repeat = Periodic(self._repeat.period_s)
            self._repeat.due(t_s)
            return True
        return self._repeat.due(t_s)
