"""A progress bar on stderr: stage, grasp try and simulated time."""
from __future__ import annotations

import sys
import time


class Progress:
    """Redraws at most a few times per wall-clock second; a plain line per 10 % when stderr is not a terminal."""

    def __init__(self, total_s: float, enabled: bool = True, stream=sys.stderr):
        self.total_s = total_s
        self.enabled = enabled
        self.stream = stream
        self.tty = enabled and stream.isatty()
        self._next_wall = 0.0
        self._next_tenth = 0.1
        self._drawn = False

    def update(self, t: float, stage: int, try_number: int) -> None:
        if not self.enabled:
            return
        fraction = min(t / self.total_s, 1.0) if self.total_s > 0 else 1.0
        if self.tty:
            now = time.monotonic()
            if now < self._next_wall:
                return
            self._next_wall = now + 0.2
            bar = "#" * int(30 * fraction)
            self.stream.write(f"\r[{bar:<30s}] {100 * fraction:5.1f} %  t = {t:7.1f} / {self.total_s:.0f} s  "
                              f"stage {stage}  try {try_number}  ")
            self.stream.flush()
            self._drawn = True
        elif fraction >= self._next_tenth:
            self._next_tenth += 0.1
            self.stream.write(f"{100 * fraction:3.0f} %  t = {t:.0f} s  stage {stage}  try {try_number}\n")
            self.stream.flush()

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
