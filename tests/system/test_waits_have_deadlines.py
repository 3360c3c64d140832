"""Every wait checks its deadline whatever arrives: steady traffic that is not what is
awaited must not disable a timeout (it once held the suite for 17 minutes)."""
from __future__ import annotations

import threading
import time

import can
import pytest

from bench.canbus import codec, ids
from bench.cosim.lockstep import Lockstep
from bench.errors import RunAborted
from bench.cosim.port import BenchPort

D = ids.DataTypeId


def _status_frame(node_id: int, transfer_id: int) -> can.Message:
    payload = codec.message(D.NODE_STATUS, uptime_sec=1, health=0, mode=0)
    return codec.encode(payload, source_node_id=node_id, transfer_id=transfer_id & 0x1F, priority=ids.PRIORITY_LOW)[0]


class Chatter:
    """Another node on a python-can virtual bus sending a frame every ``period_s`` until stopped."""

    def __init__(self, channel: str, node_id: int, period_s: float = 0.001):
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.node_id, self.period_s = node_id, period_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        k = 0
        while not self._stop.is_set():
            self.bus.send(_status_frame(self.node_id, k))
            k += 1
            time.sleep(self.period_s)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.bus.shutdown()


def test_port_receive_returns_on_time_under_steady_frames_it_skips():
    """Frames claiming one of the bench's node ids are skipped (node-id conflicts); a steady
    stream of them must still let receive() return None after its timeout."""
    with can.Bus(interface="virtual", channel="deadline-port") as bus, \
            Chatter("deadline-port", int(ids.NodeId.AHRS)):
        port = BenchPort(bus, [ids.NodeId.AHRS], clock=lambda: 0.0)
        time.sleep(0.05)
        assert port.receive(0.3) is None
        assert port.errors["own_id_conflict"] > 0        # it did see the stream


def test_lockstep_wait_times_out_under_steady_traffic_that_is_not_the_answer():
    with can.Bus(interface="virtual", channel="deadline-lockstep") as bus, \
            Chatter("deadline-lockstep", int(ids.NodeId.CONTROLLER)):
        port = BenchPort(bus, [ids.NodeId.AHRS], clock=lambda: 0.0)
        lockstep = Lockstep(sensor_timeout_s=0.5, timeout_s=0.5)
        delivered = []
        with pytest.raises(RunAborted, match="lockstep timeout"):
            lockstep.await_answer(port, lambda transfer, t: delivered.append(transfer), None, 0.0)
        assert delivered                                   # the traffic went to the restbus all along
