"""The one rate clock of the bench: when a periodic output is due, on simulated time.

Devices (:mod:`bench.devices`), the controller's schedule and
:class:`bench.canbus.node.NodeStatusClock` all use it.
"""
from __future__ import annotations

import math

#: Two instants closer than this (s) are the same (float noise of k h).
TOLERANCE_S = 1e-9


class RateClock:
    """Says when a periodic output is due, on simulated time (s).

    Due at ``t0, t0 + 1/rate_hz, ...`` where ``t0`` is the first time asked;
    counts periods (no accumulated rounding), tolerates 1 ns of float noise,
    and after a gap of a whole period or more resumes from the current time
    instead of bursting (so a far-future time costs nothing either).
    """

    def __init__(self, rate_hz: float) -> None:
        if not (rate_hz > 0 and math.isfinite(rate_hz)):
            raise ValueError(f"RateClock: rate_hz must be a positive number (Hz), got {rate_hz!r}")
        self.period_s = 1.0 / rate_hz
        self._t0: float | None = None
        self._k = 0
        self._next_s = -math.inf          # t0 + k period, less the tolerance

    @classmethod
    def every(cls, period_s: float) -> "RateClock":
        """A clock due once per ``period_s`` (s)."""
        if not (period_s > 0 and math.isfinite(period_s)):
            raise ValueError(f"RateClock: period_s must be a positive number (s), got {period_s!r}")
        return cls(1.0 / period_s)

    def due(self, t: float) -> bool:
        """True if an output is due at ``t`` (s); it then counts as sent."""
        if t < self._next_s:
            return False
        if self._t0 is None:
            self._t0, self._k = t, 1
        else:
            self._k += 1
            if t + TOLERANCE_S >= self._t0 + self._k * self.period_s:  # fell behind by a whole period: skip ahead
                self._t0, self._k = t, 1
        self._next_s = self._t0 + self._k * self.period_s - TOLERANCE_S
        return True

    def pending(self, t: float) -> bool:
        """Whether :meth:`due` at ``t`` would say True (without counting it)."""
        return t >= self._next_s
