"""Waiting for frames: polling first changes how long a receive sleeps, never what it returns."""
from __future__ import annotations

import can

from bench.canbus import wait


def _frame(i: int) -> can.Message:
    return can.Message(arbitration_id=0x100 + i, is_extended_id=True, data=bytes([i]))


def test_frames_come_out_in_bus_order_whatever_the_spin():
    with (can.Bus(interface="virtual", channel="wait-order") as tx,
          can.Bus(interface="virtual", channel="wait-order") as rx):
        for i in range(20):
            tx.send(_frame(i))
        got = [wait.recv(rx, 1.0, spin_s=s) for s in (0.0, 1e-6, 0.01, 1.0) * 5]
        assert [m.arbitration_id for m in got] == [0x100 + i for i in range(20)]
        assert wait.recv(rx, 0.0) is None                          # timeout 0: a poll
        assert wait.recv(rx, 0.05, spin_s=0.01) is None            # nothing: spins, then sleeps the rest, None


def test_a_frame_sent_while_the_receiver_sleeps_is_received():
    import threading
    with (can.Bus(interface="virtual", channel="wait-late") as tx,
          can.Bus(interface="virtual", channel="wait-late") as rx):
        timer = threading.Timer(0.05, lambda: tx.send(_frame(7)))
        timer.start()
        try:
            msg = wait.recv(rx, 5.0, spin_s=0.001)                 # spin ends long before the frame comes
        finally:
            timer.join()
        assert msg is not None and msg.arbitration_id == 0x107
