"""The lockstep wait of runs that share a machine: blocking unless the environment sets a spin;
what a wait returns never changes."""
from __future__ import annotations

import logging

import can

from bench.canbus import wait


def test_no_spin_unless_the_environment_sets_one(monkeypatch, caplog):
    monkeypatch.delenv(wait.SPIN_ENV, raising=False)
    assert wait.spin_from_env() == 0.0
    for text, expected in (("0", 0.0), ("0.001", 0.001), ("", 0.0)):
        monkeypatch.setenv(wait.SPIN_ENV, text)
        assert wait.spin_from_env() == expected
    for text in ("-1", "fast", "nan"):
        monkeypatch.setenv(wait.SPIN_ENV, text)
        with caplog.at_level(logging.WARNING, logger=wait.__name__):
            caplog.clear()
            assert wait.spin_from_env() == 0.0
        assert wait.SPIN_ENV in caplog.text and repr(text) in caplog.text   # said, not silently taken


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
        for text in ("", "0.002"):                                  # nothing there: a spin, then a sleep, then None
            monkeypatch.setenv(wait.SPIN_ENV, text)
            assert wait.recv(rx, 0.02) is None
        assert wait.recv(rx, 0.05, spin_s=0.1) is None              # a spin longer than the timeout ends with it
