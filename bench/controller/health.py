"""ESC health as the controller sees it on the bus: errors reported, node offline.

Fed with esc.Status (error_count per esc_index) and the ESC nodes' NodeStatus, on
simulated time.  An ESC is in trouble when

- its error_count rose within the last ``hold_s`` seconds,
- its own NodeStatus health is WARNING or worse, or
- it is offline: neither NodeStatus nor esc.Status for 3 s (DroneCAN's
  NodeStatus.OFFLINE_TIMEOUT_MS), counted from the first time the controller knew.

Any ESC in trouble makes the controller's health WARNING.  Every change of an
ESC's condition is logged.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Sequence

from bench.canbus.node import OFFLINE_TIMEOUT_S

log = logging.getLogger("bench.controller")



@dataclass
class _Esc:
    index: int
    node_id: int
    last_seen_s: float | None = None
    error_count: int | None = None
    last_error_s: float | None = None
    node_health: int = 0
    problem: str = ""


class EscHealth:
    """Health bookkeeping of the thruster ESCs (``node_ids[i]`` drives esc_index i)."""

    def __init__(self, node_ids: Sequence[int], *, hold_s: float = 3.0):
        self._escs = [_Esc(index, int(node_id)) for index, node_id in enumerate(node_ids)]
        self._by_node = {esc.node_id: esc for esc in self._escs}
        self.hold_s = hold_s
        self._start_s: float | None = None

    def on_status(self, t_s: float, esc_index: int, error_count: int) -> None:
        """esc.Status of ``esc_index`` received at simulated time t_s (s)."""
        if not 0 <= esc_index < len(self._escs):
            log.warning("esc.Status with esc_index %d: no such thruster (expected 0..%d)",
                        esc_index, len(self._escs) - 1)
            return
        esc = self._escs[esc_index]
        esc.last_seen_s = t_s
        if esc.error_count is not None and error_count > esc.error_count:
            esc.last_error_s = t_s
            log.debug("ESC %d (node %d): error_count %d -> %d",
                      esc_index + 1, esc.node_id, esc.error_count, error_count)
        esc.error_count = error_count

    def on_node_status(self, t_s: float, node_id: int, health: int) -> None:
        """NodeStatus of any node; those of ESC nodes count."""
        esc = self._by_node.get(node_id)
        if esc is not None:
            esc.last_seen_s = t_s
            esc.node_health = health

    def problems(self, t_s: float) -> dict[int, str]:
        """{esc_index: reason} of the ESCs in trouble at t_s (s); logs every change."""
        if self._start_s is None:
            self._start_s = t_s
        found = {}
        for esc in self._escs:
            problem = self._problem(esc, t_s)
            if problem != esc.problem:
                if problem:
                    log.warning("t=%.3f s: ESC %d (node %d) %s (error_count %s)", t_s, esc.index + 1, esc.node_id,
                                problem, esc.error_count)
                else:
                    log.info("t=%.3f s: ESC %d (node %d) back to normal", t_s, esc.index + 1, esc.node_id)
                esc.problem = problem
            if problem:
                found[esc.index] = problem
        return found

    def _problem(self, esc: _Esc, t_s: float) -> str:
        seen = esc.last_seen_s if esc.last_seen_s is not None else self._start_s
        if t_s - seen > OFFLINE_TIMEOUT_S:
            return "offline (no NodeStatus or esc.Status for 3 s)"
        if esc.last_error_s is not None and t_s - esc.last_error_s <= self.hold_s:
            return "reports errors"
        if esc.node_health >= 1:
            return f"NodeStatus health {esc.node_health}"
        return ""
