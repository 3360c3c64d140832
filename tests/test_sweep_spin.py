"""The lockstep spin of runs that share a machine: a preempted spin pauses it, doubling; the
environment fixes it; what a wait returns never changes."""
from __future__ import annotations

import can

from bench.canbus import wait


def test_a_preempted_spin_pauses_the_spin_and_an_undisturbed_one_shortens_the_pause():
    b = wait.SpinBudget()
    assert b.next_spin_s() == wait.DEFAULT_SPIN_S
    b.observe(preempted=True)
    assert [b.next_spin_s() for _ in range(wait.MIN_BACKOFF)] == [0.0] * wait.MIN_BACKOFF
    assert b.next_spin_s() == wait.DEFAULT_SPIN_S                 # then it tries again
    b.observe(preempted=True)
    assert b.skip == 2 * wait.MIN_BACKOFF                          # twice as long the next time
    for _ in range(20):
        b.observe(preempted=True)
    assert b.skip == wait.MAX_BACKOFF
    b.skip = 0
    for _ in range(20):
        b.observe(preempted=False)
    assert b.backoff == wait.MIN_BACKOFF and b.next_spin_s() == wait.DEFAULT_SPIN_S


def test_the_environment_fixes_the_spin(monkeypatch):
    monkeypatch.delenv(wait.SPIN_ENV, raising=False)
    assert wait.fixed_spin_s() is None
    for text, expected in (("0", 0.0), ("0.001", 0.001), ("-1", None), ("fast", None), ("", None)):
        monkeypatch.setenv(wait.SPIN_ENV, text)
        assert wait.fixed_spin_s() == expected


def test_every_policy_returns_the_frames_in_bus_order(monkeypatch):
    with (can.Bus(interface="virtual", channel="spin-order") as tx,
          can.Bus(interface="virtual", channel="spin-order") as rx):
        for i in range(12):
            tx.send(can.Message(arbitration_id=0x200 + i, is_extended_id=True, data=bytes([i])))
        got = []
        for text in ("", "0", "0.002") * 4:
            monkeypatch.setenv(wait.SPIN_ENV, text)
            got.append(wait.recv(rx, 1.0))
        assert [m.arbitration_id for m in got] == [0x200 + i for i in range(12)]
        monkeypatch.delenv(wait.SPIN_ENV)
        assert wait.recv(rx, 0.02) is None                          # nothing: the adaptive spin, then a sleep
        assert wait.budget(rx) is wait.budget(rx)                   # one budget per bus
