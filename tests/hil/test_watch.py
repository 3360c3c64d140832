"""The bench side of real ESCs (RealEsc), the real-time pacer and the watch, on fake clocks."""
from __future__ import annotations

import numpy as np
import pytest

from bench.events import EventLog
from bench.canbus import codec, ids
from bench.devices.esc import EscFault, RealEsc
from bench.hil.watch import ControllerSilent, Pacer, Watch

D = ids.DataTypeId


class Clock:
    def __init__(self, now: float = 100.0):
        self.now = now

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.now += s


def status(index: int, node: int, rpm: int = 1000, **values) -> codec.Transfer:
    return codec.Transfer(D.ESC_STATUS, node, 0, 16, codec.message(D.ESC_STATUS, rpm=rpm, esc_index=index, **values))


def node_status(node: int, health: int) -> codec.Transfer:
    return codec.Transfer(D.NODE_STATUS, node, 0, 24, codec.message(D.NODE_STATUS, health=health))


def test_a_real_esc_takes_rpm_and_telemetry_from_its_own_esc_status():
    clock = Clock()
    esc = RealEsc(1, clock)
    assert not esc.heard
    assert esc.handle(status(1, 22, rpm=-1234, voltage=15.5, current=3.25, temperature=301.0, error_count=7), 2.0)
    assert esc.step(2.0, 0.01) == -1234.0
    assert esc.telemetry == (15.5, 3.25, 301.0, 7)
    assert not esc.handle(status(2, 23), 2.0)                       # another ESC's, from its own node
    assert esc.heard and esc.updated_s == 2.0


def test_a_wrong_or_duplicate_esc_index_ends_the_run_with_a_message_naming_the_esc():
    esc = RealEsc(1, Clock())
    with pytest.raises(EscFault, match=r"ESC 2 \(node 22\) reports esc_index 2, expected 1"):
        esc.handle(status(2, 22), 1.0)
    with pytest.raises(EscFault, match=r"node 23 reports esc_index 1, the index of ESC 2 \(node 22\): a duplicate"):
        esc.handle(status(1, 23), 1.0)
    assert EscFault("x").exit_status == 3


def test_health_error_is_one_alert_and_the_worst_health_is_kept():
    esc = RealEsc(0, Clock())
    assert esc.handle(node_status(21, 1), 0.5)
    assert esc.take_alerts() == []
    esc.handle(node_status(21, 2), 1.0)
    esc.handle(node_status(21, 3), 2.0)                             # still bad: no second alert
    assert esc.take_alerts() == ["ESC 1 (node 21) reports health ERROR at t = 1.00 s"]
    esc.handle(node_status(21, 0), 3.0)
    assert esc.worst_health == 3 and esc.health == 0
    assert not esc.handle(node_status(22, 2), 3.0)                 # not its node


def test_the_watch_ends_the_run_on_a_silent_esc_with_an_event_never_holding_its_thrust():
    clock = Clock()
    esc = RealEsc(1, clock)
    events = EventLog()
    watch = Watch([esc], 0.3, None, 5.0, events, clock)
    esc.handle(status(1, 22), 21.4)
    clock.now += 0.29
    watch.saw(codec.Transfer(D.ESC_RAW_COMMAND, int(ids.NodeId.CONTROLLER), 0, 0, None))
    watch.check(21.69)
    clock.now += 0.02
    with pytest.raises(EscFault, match=r"ESC 2 \(node 22\) silent since t = 21.4 s"):
        watch.check(21.71)
    assert events[-1].kind == "esc_silent" and events[-1].time_s == 21.71 and "wall_s" in events[-1].as_dict()


class Exited:
    def __init__(self, code):
        self.code = code

    def exit_code(self):
        return self.code


def test_the_watch_ends_the_run_when_the_controller_exits_or_stops_answering():
    clock = Clock()
    with pytest.raises(ControllerSilent, match="exited with status -9 at t = 11.00 s"):
        Watch([], 0.3, Exited(-9), 5.0, [], clock).check(11.0)
    watch = Watch([], 0.3, Exited(None), 0.5, [], clock)
    clock.now += 0.4
    watch.check(0.4)
    clock.now += 0.2
    with pytest.raises(ControllerSilent, match="no esc.RawCommand for 0.5 s"):
        watch.check(0.6)


def test_the_pacer_keeps_absolute_deadlines_and_counts_missed_ones():
    clock = Clock(0.0)
    pacer = Pacer(0.01, clock, clock.sleep)
    for k in range(10):
        if k == 3:
            clock.now += 0.025                 # one step overran: later steps keep their own deadlines
        pacer.wait(k * 0.01)
        clock.now += 0.001                     # the step's work
    summary = pacer.summary()
    assert summary["steps"] == 10 and summary["missed_deadlines"] == 1
    assert pacer.lateness_s[3] == pytest.approx(0.016, abs=1e-9)
    assert pacer.lateness_s[4] == pytest.approx(0.007, abs=1e-9) and pacer.lateness_s[5] == 0.0
    assert clock.now == pytest.approx(0.091, abs=1e-9)              # no drift: step 9 began at 0.09
    assert sum(summary["jitter_histogram"]["counts"]) == 10


def test_the_report_shows_the_jitter_of_a_real_time_run_and_the_esc_telemetry():
    from bench.report import html
    from bench.report.synthetic import synthetic_telemetry

    clock = Clock(0.0)
    pacer = Pacer(0.01, clock, clock.sleep)
    for k in range(50):
        pacer.wait(k * 0.01)
        clock.now += 0.0003 if k % 10 else 0.025          # a step in ten overruns: the next misses its deadline
    summary = {"verdict": "pass", "realtime": pacer.summary()}
    assert summary["realtime"]["missed_deadlines"] == 5
    page = html.render(summary, synthetic_telemetry(np.random.default_rng(0)), {})
    assert ("<h2>Real time</h2>" in page
            and page.count('title="') >= len(summary["realtime"]["jitter_histogram"]["counts"]))
    assert "<th>missed deadlines</th><td>5</td>" in page
    assert "<h2>Real time</h2>" not in html.render({"verdict": "pass"}, synthetic_telemetry(np.random.default_rng(0)),
                                                   {})
