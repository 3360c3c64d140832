"""A run's events: typed, kept in order, written to summary.json in their JSON form."""
from __future__ import annotations

import json

from bench.events import Event, EventLog


def test_the_log_keeps_the_order_and_writes_the_summary_form():
    log = EventLog()
    log.add(1.25, "fault_start", "esc_dead (index=2) from 1.25 s")
    log.add(3.0, "esc_silent", "ESC 2 silent", wall_s=2.5)
    log.add(4.0, "grasp", "try 1")
    assert [e.kind for e in log] == ["fault_start", "esc_silent", "grasp"] and len(log) == 3
    assert log.of("grasp") == [Event(4.0, "grasp", "try 1")]
    text = json.dumps(log.as_json())
    assert text == ('[{"time_s": 1.25, "kind": "fault_start", "detail": "esc_dead (index=2) from 1.25 s"}, '
                    '{"time_s": 3.0, "wall_s": 2.5, "kind": "esc_silent", "detail": "ESC 2 silent"}, '
                    '{"time_s": 4.0, "kind": "grasp", "detail": "try 1"}]')
