"""When the controller sends its slower messages, on simulated time (the one
:class:`~bench.canbus.clock.RateClock` of the bench)."""
from __future__ import annotations

from bench.canbus.clock import RateClock


class OnChange:
    """A value to send when it changes and again every ``repeat_s`` of simulated time."""

    def __init__(self, repeat_s: float = 1.0):
        self._repeat_s = repeat_s
        self._repeat = RateClock.every(repeat_s)
        self._sent = None

    def due(self, t_s: float, value) -> bool:
        if value is None:
            return False
        if value != self._sent:
            self._sent = value
            self._repeat = RateClock.every(self._repeat_s)
            self._repeat.due(t_s)
            return True
        return self._repeat.due(t_s)
