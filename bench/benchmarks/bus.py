"""Benchmark of the bus: ``python -m bench.benchmarks.bus [frames]``.

Prints and returns

* frames per second from one process to another on the default bus (one way,
  as fast as the sender can go; frames the receiver missed are counted),
* round trips per second (send a frame, wait for the other process's answer:
  what a lockstep co-simulation step pays per exchange), raw frames and whole
  DroneCAN transfers through :class:`~bench.canbus.node.Node`,
* microseconds per build, encode and decode of ahrs.Solution (5 classic frames,
  1 CAN FD frame) and esc.RawCommand (1 frame), with stock dronecan for comparison.

The other process is this module run with ``--child``; it is always ended
(it quits by itself after its work or ``CHILD_LIFETIME_S``, and is killed if
it is still there).
"""
from __future__ import annotations

import json
import subprocess
import sys
import time
from typing import Callable

import can
import dronecan

from bench.canbus import codec, ids
from bench.canbus.bus import BusSpec, open_bus
from bench.canbus.ids import DataTypeId, NodeId
from bench.canbus.node import Node

CHILD_LIFETIME_S = 60.0
_DATA, _END, _ECHO = 0x1000001, 0x1000002, 0x1000003


# ---------------------------------------------------------------------- the other process
def _child(mode: str, spec_text: str) -> None:
    """Runs in the child: ``count`` frames until the end marker, or ``echo`` each frame back."""
    deadline = time.monotonic() + CHILD_LIFETIME_S
    if mode == "transfer":
        _child_transfers(spec_text, deadline)
        return
    bus = open_bus(BusSpec.parse(spec_text))
    try:
        print("ready", flush=True)
        count, first, last = 0, None, None
        while time.monotonic() < deadline:
            msg = bus.recv(0.5)
            if msg is None or msg.arbitration_id == _ECHO:
                continue
            if msg.arbitration_id == _END:
                break
            if mode == "echo":
                bus.send(can.Message(arbitration_id=_ECHO, is_extended_id=True, data=msg.data))
                continue
            now = time.perf_counter()
            first = now if first is None else first
            last, count = now, count + 1
        print(json.dumps({"received": count, "seconds": (last - first) if count > 1 else 0.0}), flush=True)
    finally:
        bus.shutdown()


def _child_transfers(spec_text: str, deadline: float) -> None:
    with Node(open_bus(BusSpec.parse(spec_text)), NodeId.ESC1) as node:
        print("ready", flush=True)
        while time.monotonic() < deadline:
            transfer = node.receive(0.5)
            if transfer is None:
                continue
            if transfer.data_type_id == DataTypeId.NODE_STATUS:
                break
            node.publish(codec.message(DataTypeId.ESC_STATUS, rpm=transfer.payload.cmd[0], esc_index=0))
        print(json.dumps({}), flush=True)


def _spawn(mode: str, spec: BusSpec) -> subprocess.Popen:
    child = subprocess.Popen(
        [sys.executable, "-m", "bench.benchmarks.bus", "--child", mode, str(spec)],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, text=True,
    )
    if child.stdout.readline().strip() != "ready":
        child.kill()
        raise RuntimeError(f"bus benchmark: the child process ({mode}) did not start")
    return child


def _finish(child: subprocess.Popen) -> dict:
    try:
        out, _ = child.communicate(timeout=CHILD_LIFETIME_S)
        return json.loads(out.strip().splitlines()[-1])
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()


# ---------------------------------------------------------------------- measurements
def one_way(spec: BusSpec, frames: int) -> dict[str, float]:
    """Frames per second one process sends and another receives."""
    child = _spawn("count", spec)
    bus = open_bus(spec)
    try:
        data = bytes(range(7)) + b"\xc0"
        start = time.perf_counter()
        for _ in range(frames):
            bus.send(can.Message(arbitration_id=_DATA, is_extended_id=True, data=data))
        sent_s = time.perf_counter() - start
        time.sleep(0.2)  # let the receiver drain before the end marker
        bus.send(can.Message(arbitration_id=_END, is_extended_id=True, data=b"\xc0"))
        result = _finish(child)
    finally:
        bus.shutdown()
        if child.poll() is None:
            child.kill()
    received, seconds = result["received"], result["seconds"]
    return {
        "send_frames_per_s": frames / sent_s,
        "receive_frames_per_s": received / seconds if seconds > 0 else 0.0,
        "frames_lost": frames - received,
    }


def round_trips(spec: BusSpec, count: int) -> float:
    """Raw frame round trips per second (send, wait for the child's echo)."""
    child = _spawn("echo", spec)
    bus = open_bus(spec)
    try:
        data = b"\x00\xc0"
        start = time.perf_counter()
        for _ in range(count):
            bus.send(can.Message(arbitration_id=_DATA, is_extended_id=True, data=data))
            while (msg := bus.recv(5.0)) is not None and msg.arbitration_id != _ECHO:
                pass
            if msg is None:
                raise RuntimeError("bus benchmark: the echo process stopped answering")
        seconds = time.perf_counter() - start
        bus.send(can.Message(arbitration_id=_END, is_extended_id=True, data=b"\xc0"))
        _finish(child)
    finally:
        bus.shutdown()
        if child.poll() is None:
            child.kill()
    return count / seconds


def transfer_round_trips(spec: BusSpec, count: int) -> float:
    """DroneCAN round trips per second: RawCommand out, esc.Status back, through Node on both sides."""
    child = _spawn("transfer", spec)
    try:
        with Node(open_bus(spec), NodeId.CONTROLLER) as node:
            start = time.perf_counter()
            for k in range(count):
                node.publish(codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[k % 8000, 0, 0, 0]), priority=8)
                reply = node.receive(5.0)
                if reply is None:
                    raise RuntimeError("bus benchmark: the ESC process stopped answering")
            seconds = time.perf_counter() - start
            node.publish(codec.message(DataTypeId.NODE_STATUS))
            _finish(child)
    finally:
        if child.poll() is None:
            child.kill()
    return count / seconds


def per_call_us(fn: Callable[[], object], repeats: int) -> float:
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats * 1e6


def codec_timings(repeats: int) -> dict[str, float]:
    """Microseconds per call of the codec, and of stock dronecan doing the same.

    Classic frames (``encode``, ``decode``) and CAN FD, the default bus (``fd ...``);
    ``build+encode fd`` is what a publisher pays per message, ``decode+values fd``
    what a receiver pays until it holds the numbers of the message's arrays.
    """
    ahrs_fields = dict(timestamp={"usec": 1_230_000}, orientation_xyzw=[0.01, -0.02, 0.3, 0.95],
                       angular_velocity=[0.01, 0.02, -0.03], linear_acceleration=[0.1, -0.2, -9.81])
    cases = {
        "ahrs.Solution": (DataTypeId.AHRS_SOLUTION, ahrs_fields),
        "esc.RawCommand": (DataTypeId.ESC_RAW_COMMAND, dict(cmd=[100, -200, 300, 8191])),
    }
    out = {}
    for name, (dtid, fields) in cases.items():
        payload = codec.message(dtid, **fields)
        stock_payload = codec.to_dronecan(payload)           # the same message as a dronecan value
        arrays = [key for key, value in fields.items() if isinstance(value, list)]
        frames = codec.encode(payload, source_node_id=NodeId.AHRS, transfer_id=1, priority=ids.PRIORITY_HIGH)
        fd_frames = codec.encode(payload, source_node_id=NodeId.AHRS, transfer_id=1, priority=8, fd=True)
        reassembler = codec.Reassembler()
        stock_frames = [dronecan.transport.Frame(f.arbitration_id, f.data) for f in frames]

        def stock_decode():
            dronecan.transport.Transfer().from_frames(stock_frames)

        def build_encode_fd():
            codec.encode(codec.message(dtid, **fields), source_node_id=NodeId.AHRS, transfer_id=1, priority=8, fd=True)

        def decode_values_fd():
            transfer = [reassembler.feed(f) for f in fd_frames][-1]
            return [codec.values(getattr(transfer.payload, key)) for key in arrays]

        out[f"{name} frames"] = len(frames)
        out[f"{name} build us"] = per_call_us(lambda: codec.message(dtid, **fields), repeats)
        out[f"{name} encode us"] = per_call_us(
            lambda: codec.encode(payload, source_node_id=NodeId.AHRS, transfer_id=1, priority=8), repeats)
        out[f"{name} decode us"] = per_call_us(lambda: [reassembler.feed(f) for f in frames], repeats)
        out[f"{name} stock encode us"] = per_call_us(
            lambda: dronecan.transport.Transfer(transfer_id=1, source_node_id=40, payload=stock_payload,
                                                transfer_priority=8).to_frames(), repeats)
        out[f"{name} stock decode us"] = per_call_us(stock_decode, repeats)
        out[f"{name} fd frames"] = len(fd_frames)
        out[f"{name} fd encode us"] = per_call_us(
            lambda: codec.encode(payload, source_node_id=NodeId.AHRS, transfer_id=1, priority=8, fd=True), repeats)
        out[f"{name} fd decode us"] = per_call_us(lambda: [reassembler.feed(f) for f in fd_frames], repeats)
        out[f"{name} build+encode fd us"] = per_call_us(build_encode_fd, repeats)
        out[f"{name} decode+values fd us"] = per_call_us(decode_values_fd, repeats)
    return out


def run(frames: int = 20_000, round_trip_count: int = 2_000, repeats: int = 2_000,
        spec: str | None = None) -> dict[str, float]:
    """All bus figures (printed, and returned as a dict)."""
    bus_spec = BusSpec.parse(spec) if spec else BusSpec.fresh_default()
    results: dict[str, float] = {}
    results.update(one_way(bus_spec, frames))
    results["frame_round_trips_per_s"] = round_trips(bus_spec, round_trip_count)
    results["transfer_round_trips_per_s"] = transfer_round_trips(bus_spec, round_trip_count)
    results.update(codec_timings(repeats))
    print(f"bus benchmark on {bus_spec} ({frames:,} frames one way, {round_trip_count:,} round trips)")
    for name, value in results.items():
        text = f"{value:,.0f}" if abs(value) >= 100 else f"{value:.1f}"
        print(f"  {name:<34} {text:>12}")
    return results


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"] and len(argv) == 3:
        _child(argv[1], argv[2])
        return 0
    run(int(argv[0]) if argv else 20_000)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
