"""What happened during a run, when: the typed :class:`Event` and the run's :class:`EventLog`.

Every part of a run that notes something (a grasp, a fault switching on, the controller's mode,
a node-id conflict, a real ESC's alert) adds an :class:`Event` to the one log of the run, which
summary.json writes as its ``events`` list (:meth:`EventLog.as_json`).  Times are s of simulated
time as the part stamps them; ``wall_s`` (s of wall clock since the loop began) only in real time.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator


@dataclass(frozen=True)
class Event:
    """Something that happened at ``time_s`` (s of simulated time): its ``kind`` and a readable ``detail``."""

    time_s: float
    kind: str
    detail: str
    wall_s: float | None = None         # real time: s of wall clock since the loop began

    def as_dict(self) -> dict[str, Any]:
        """The event as summary.json writes it: time_s, wall_s (real time only), kind, detail."""
        stamp = {"time_s": self.time_s} if self.wall_s is None else {"time_s": self.time_s, "wall_s": self.wall_s}
        return {**stamp, "kind": self.kind, "detail": self.detail}


class EventLog:
    """The events of one run, in the order they were noted."""

    def __init__(self) -> None:
        self._events: list[Event] = []

    def add(self, time_s: float, kind: str, detail: str, wall_s: float | None = None) -> Event:
        event = Event(time_s, kind, detail, wall_s)
        self._events.append(event)
        return event

    def of(self, kind: str) -> list[Event]:
        return [e for e in self._events if e.kind == kind]

    def __iter__(self) -> Iterator[Event]:
        return iter(self._events)

    def __len__(self) -> int:
        return len(self._events)

    def __getitem__(self, i: int) -> Event:
        return self._events[i]

    def as_json(self) -> list[dict[str, Any]]:
        return [e.as_dict() for e in self._events]
