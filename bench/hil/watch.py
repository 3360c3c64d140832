"""Real-time runs: absolute-deadline pacing, and the watch on hardware and the controller.

:class:`Pacer` paces step k at the wall-clock deadline wall0 + k h (absolute: a late step
does not shift the next ones, no drift) and keeps each step's lateness, the jitter, for
summary.json (p50, p99, max, missed deadlines: a step later than h) and the report's
histogram.  :class:`Watch` is checked every step of a real-time run: a real ESC whose
esc.Status stopped for ``[run].esc_timeout_s`` (wall clock), a real ESC's NodeStatus
health ERROR or CRITICAL, a controller process that exited or a controller silent for
``[run].lockstep_timeout_s``.  :func:`await_escs` waits before t = 0 for every real ESC.
"""
from __future__ import annotations

import time
from typing import Callable, Sequence

import numpy as np

from .. import errors
from ..canbus import codec
from ..canbus.ids import is_answer
from ..devices.esc import EscFault, RealEsc
from ..events import EventLog

#: Jitter histogram bin edges (s): 0 to 2 ms by 0.1 ms, then to one step and beyond.
HISTOGRAM_EDGES_S = (*(i * 1e-4 for i in range(21)), 5e-3, 1e-2, 1e9)


class ControllerSilent(errors.RunAborted):
    """The controller crashed or stopped answering in a real-time run."""


class Pacer:
    """Step k starts at wall0 + k h (s, ``time.perf_counter``); lateness per step kept."""

    def __init__(self, h: float, clock: Callable[[], float] = time.perf_counter, sleep=time.sleep):
        self.h = h
        self.clock, self.sleep = clock, sleep
        self.wall0: float | None = None
        self.lateness_s: list[float] = []

    def wait(self, t: float) -> float:
        """Sleep until the deadline of the step at simulated time ``t``; its lateness (s)."""
        if self.wall0 is None:
            self.wall0 = self.clock() - t
        deadline = self.wall0 + t
        if (ahead := deadline - self.clock()) > 0:
            self.sleep(ahead)
        late = max(0.0, self.clock() - deadline)
        self.lateness_s.append(late)
        return late

    def summary(self) -> dict:
        """summary.json's ``realtime``: jitter percentiles and missed deadlines, with a histogram."""
        late = np.asarray(self.lateness_s)
        if not late.size:
            return {"steps": 0, "missed_deadlines": 0}
        counts, _ = np.histogram(late, bins=HISTOGRAM_EDGES_S)
        return {
            "steps": int(late.size), "period_s": self.h,
            "jitter_p50_s": float(np.percentile(late, 50)), "jitter_p99_s": float(np.percentile(late, 99)),
            "jitter_max_s": float(late.max()), "jitter_mean_s": float(late.mean()),
            "missed_deadlines": int(np.count_nonzero(late > self.h)),
            "jitter_histogram": {"edges_s": list(HISTOGRAM_EDGES_S[:-1]), "counts": [int(c) for c in counts]},
        }


class Watch:
    """Checked every step of a real-time run (see the module docstring); ``events`` is the run's list."""

    def __init__(self, escs: Sequence[RealEsc], esc_timeout_s: float, controller, controller_timeout_s: float,
                 events: EventLog, clock: Callable[[], float] = time.monotonic):
        self.escs = list(escs)
        self.esc_timeout_s = esc_timeout_s
        self.controller = controller
        self.controller_timeout_s = controller_timeout_s
        self.events = events
        self.clock = clock
        self.wall0 = clock()
        self.last_answer_wall_s = self.wall0
        self.worst_health = 0

    def saw(self, transfer: codec.Transfer) -> None:
        """A transfer arrived (the controller's RawCommand resets its silence)."""
        if is_answer(transfer):
            self.last_answer_wall_s = self.clock()

    def check(self, t: float) -> None:
        """Raise :class:`EscFault` or :class:`ControllerSilent` if the run cannot go on at ``t``."""
        wall = self.clock() - self.wall0
        for esc in self.escs:
            for alert in esc.take_alerts():
                self.events.add(t, "esc_health", alert, wall_s=round(wall, 3))
            since = esc.silent_since(self.esc_timeout_s)
            if since is not None:
                text = f"{esc.name} silent since t = {since:.1f} s"
                self.events.add(t, "esc_silent", f"{text} (no esc.Status for {self.esc_timeout_s:g} s of wall clock, "
                                f"[run].esc_timeout_s)", wall_s=round(wall, 3))
                raise EscFault(f"{text} (no esc.Status for more than {self.esc_timeout_s:g} s)")
        code = self.controller.exit_code() if self.controller is not None else None
        if code is not None:
            raise ControllerSilent(f"the controller exited with status {code} at t = {t:.2f} s (see controller.log)")
        if self.clock() - self.last_answer_wall_s > self.controller_timeout_s:
            raise ControllerSilent(f"the controller sent no esc.RawCommand for {self.controller_timeout_s:g} s "
                                   f"at t = {t:.2f} s (lockstep timeout)")

    @property
    def esc_health(self) -> int:
        """The worst NodeStatus health any real ESC reported (0 OK .. 3 CRITICAL)."""
        return max((esc.worst_health for esc in self.escs), default=0)


def await_escs(port, deliver: Callable[[codec.Transfer, float], object], escs: Sequence[RealEsc],
               timeout_s: float) -> None:
    """Block until every real ESC sent an esc.Status (what arrives goes to ``deliver(transfer, 0.0)``)."""
    deadline = time.monotonic() + timeout_s
    while (missing := [esc for esc in escs if not esc.heard]) and time.monotonic() < deadline:
        transfer = port.receive(0.1)
        if transfer is not None:
            deliver(transfer, 0.0)
    if missing:
        names = ", ".join(esc.name for esc in missing)
        raise EscFault(f"no esc.Status from {names} on the bus within {timeout_s:g} s (--real-esc: each real ESC "
                       f"must be node 20 + its thruster number, esc_index = thruster - 1, and publish "
                       f"uavcan.equipment.esc.Status)")
