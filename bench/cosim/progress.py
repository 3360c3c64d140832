"""A progress bar on stderr: stage, grasp try, simulated time, speed and time left."""
from __future__ import annotations

import sys
import time


class Progress:
    """Redraws at most a few times per wall-clock second; a plain line per 10 % when stderr is not a terminal.

    :meth:`note` says what the bench is doing before the loop starts (building the FMU,
    starting the controller), so that a user sees something from the first second.
    The wall clock is read here for the display only.
    """

    def __init__(self, total_s: float, enabled: bool = True, stream=sys.stderr):
        self.total_s = total_s
        self.enabled = enabled
        self.stream = stream
        self.tty = enabled and stream.isatty()
        self._next_wall = 0.0
        self._next_tenth = 0.1
        self._drawn = False
        self._wall0: float | None = None
        self._t0 = 0.0

    def note(self, text: str) -> None:
        """One line about the set-up, e.g. ``building the FMU``."""
        if self.enabled:
            self.stream.write(f"bench: {text}\n")
            self.stream.flush()

    def _speed_and_eta(self, t: float, now: float) -> str:
        wall = now - self._wall0
        if wall <= 0 or t <= self._t0:
            return ""
        speed = (t - self._t0) / wall
        left = max(0.0, self.total_s - t) / speed
        return f"{speed:5.1f}x  {left:4.0f} s left"

    def update(self, t: float, stage: int, try_number: int) -> None:
        if not self.enabled:
            return
        if self._wall0 is None:                  # the first step: speed is measured from here
            self._wall0, self._t0 = time.monotonic(), t
        fraction = min(t / self.total_s, 1.0) if self.total_s > 0 else 1.0
        if self.tty:
            now = time.monotonic()
            if now < self._next_wall:
                return
            self._next_wall = now + 0.2
            bar = "#" * int(30 * fraction)
            self.stream.write(f"\r[{bar:<30s}] {100 * fraction:5.1f} %  t = {t:7.1f} / {self.total_s:.0f} s  "
                              f"stage {stage}  try {try_number}  {self._speed_and_eta(t, now)}  ")
            self.stream.flush()
            self._drawn = True
        elif fraction >= self._next_tenth:
            self._next_tenth += 0.1
            self.stream.write(f"{100 * fraction:3.0f} %  t = {t:.0f} s  stage {stage}  try {try_number}  "
                              f"{self._speed_and_eta(t, time.monotonic())}\n")
            self.stream.flush()

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
