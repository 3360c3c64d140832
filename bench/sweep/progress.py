"""A progress bar over the runs of a sweep: done, failed, errors, ETA (on stderr)."""
from __future__ import annotations

import sys
import time
from typing import Iterable


class SweepProgress:
    """Redraws in place on a terminal; otherwise a line per finished run."""

    def __init__(self, total: int, enabled: bool = True, stream=sys.stderr):
        self.total, self.enabled, self.stream = total, enabled, stream
        self.tty = enabled and stream.isatty()
        self.t0 = time.monotonic()
        self.skipped = 0
        self._last = -1
        self._drawn = False

    def update(self, records: Iterable[dict], skipped: int | None = None) -> None:
        if skipped is not None:
            self.skipped = skipped
        records = list(records)
        done = len(records)
        if not self.enabled or done == self._last:
            return
        self._last = done
        failed = sum(r["verdict"] == "fail" for r in records)
        errors = sum(r["verdict"] == "error" for r in records)
        ran = done - self.skipped
        elapsed = time.monotonic() - self.t0
        eta = elapsed / ran * (self.total - done) if ran > 0 else None
        bar = "#" * int(30 * done / self.total) if self.total else ""
        text = (f"[{bar:<30s}] {done}/{self.total} runs  failed {failed}  errors {errors}  "
                f"ETA {'?' if eta is None else time.strftime('%H:%M:%S', time.gmtime(eta))}")
        if self.tty:
            self.stream.write("\r" + text + "  ")
            self._drawn = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False
