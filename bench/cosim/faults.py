"""Applying a scenario's faults on simulated time.

Bus faults act on the frames the bench sends (as a faulty harness would),
through :attr:`BenchPort.tx_filters`; device faults act on the restbus models;
process faults act on the controller process.  Random choices come from the
run's seeded generator, so a faulty run repeats exactly.
"""
from __future__ import annotations

import signal
from typing import Sequence

import can
import numpy as np

from ..canbus import ids
from ..scenario import faults as kinds
from ..scenario.faults import Fault

NODE_BY_NAME = {"esc1": ids.NodeId.ESC1, "esc2": ids.NodeId.ESC2, "esc3": ids.NodeId.ESC3, "esc4": ids.NodeId.ESC4,
                "gripper": ids.NodeId.GRIPPER, "ahrs": ids.NodeId.AHRS, "depth": ids.NodeId.DEPTH,
                "pilot": ids.NodeId.PILOT}


class FaultInjector:
    """``apply(t)`` once per step, before the restbus publishes."""

    def __init__(self, faults: Sequence[Fault], port, restbus, rng: np.random.Generator):
        self.faults = tuple(faults)
        self.port = port
        self.restbus = restbus
        self.rng = rng
        self.controller = None          # set by the master when it starts one
        self._active: set[int] = set()
        self._held: list[tuple[float, list[can.Message]]] = []
        self._t = 0.0
        self.log: list[dict] = []
        if self.faults:
            port.tx_filters.append(self._filter)

    # ------------------------------------------------------------------ per step
    def apply(self, t: float) -> int:
        """Switch faults on and off at time ``t``; send delayed frames that are due.

        Returns how many complete AHRS samples the released frames carried (the
        master waits for one controller answer per sample).
        """
        self._t = t
        for i, fault in enumerate(self.faults):
            on = fault.active(t)
            if on and i not in self._active:
                self._active.add(i)
                self._switch(fault, True)
                self.log.append({"time_s": t, "kind": "fault_start", "detail": fault.kind})
            elif not on and i in self._active:
                self._active.discard(i)
                self._switch(fault, False)
                self.log.append({"time_s": t, "kind": "fault_end", "detail": fault.kind})
        samples = 0
        while self._held and self._held[0][0] <= t + 1e-9:
            _, frames = self._held.pop(0)
            self.port.send_raw(frames)
            samples += _is_ahrs_transfer(frames)
        return samples

    def _switch(self, fault: Fault, on: bool) -> None:
        rb = self.restbus
        if isinstance(fault, kinds.EscDead):
            rb.rpm_override[fault.index - 1] = 0.0 if on else None
        elif isinstance(fault, kinds.EscStuck):
            rb.rpm_override[fault.index - 1] = fault.rpm if on else None
        elif isinstance(fault, kinds.EscErrors):
            rb.esc_error_rate[fault.index - 1] = fault.rate_per_s if on else 0.0
        elif isinstance(fault, kinds.SensorDropout):
            rb.sensor_mode[fault.sensor] = "dropout" if on else "ok"
        elif isinstance(fault, kinds.SensorFreeze):
            rb.sensor_mode[fault.sensor] = "freeze" if on else "ok"
        elif isinstance(fault, kinds.SensorBias):
            rb.sensor_bias[fault.sensor] = fault.bias if on else 0.0
        elif isinstance(fault, kinds.GripperFailClose):
            rb.gripper_fail_close = on
        elif isinstance(fault, kinds.GripperOpen):
            if on:
                rb.force_gripper_open()
        elif isinstance(fault, kinds.ControllerKill):
            if on and self.controller is not None:
                self.controller.signal(signal.SIGKILL)
        elif isinstance(fault, kinds.ControllerHang):
            if self.controller is not None:
                self.controller.signal(signal.SIGSTOP if on else signal.SIGCONT)
        # bus faults act in _filter while active

    # ------------------------------------------------------------------ frames
    def _filter(self, t: float, node_id: int, frames: list[can.Message]) -> list[can.Message]:
        for i in sorted(self._active):
            fault = self.faults[i]
            if isinstance(fault, kinds.NodeSilent) and NODE_BY_NAME[fault.node] == node_id:
                return []
            if isinstance(fault, kinds.BusDrop):
                frames = [f for f in frames if self.rng.random() >= fault.rate]
            elif isinstance(fault, kinds.BusCorrupt):
                frames = [self._corrupt(f) if self.rng.random() < fault.rate else f for f in frames]
            elif isinstance(fault, kinds.BusDelay) and frames:
                self._held.append((t + fault.delay_s, frames))
                return []
        return frames

    def _corrupt(self, frame: can.Message) -> can.Message:
        """Flip one random bit of one payload byte (never the tail byte)."""
        data = bytearray(frame.data)
        if len(data) > 1:
            i = int(self.rng.integers(0, len(data) - 1))
            data[i] ^= 1 << int(self.rng.integers(0, 8))
        return can.Message(arbitration_id=frame.arbitration_id, is_extended_id=True, data=bytes(data))


def _is_ahrs_transfer(frames: list[can.Message]) -> int:
    if not frames:
        return 0
    dtid = (frames[0].arbitration_id >> 8) & 0xFFFF
    return int(dtid == ids.DataTypeId.AHRS_SOLUTION and frames[-1].data[-1] & 0x40 and frames[0].data[-1] & 0x80)
