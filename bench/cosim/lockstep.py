"""Lockstep: what the controller owes the bench for a step, and the wait for it.

The bench relies on the controller contract (docs/controller.md) and on nothing
else of the controller: the answer rule of :class:`ControllerAnswers` is the
contract's, and its one timing value, the failsafe timeout, is the scenario's
``[run].sensor_timeout_s`` (the contract requires it of any controller).

:class:`Lockstep` is fed by the port with every transfer it puts on the bus
(``BenchPort.on_sent``: the frames as they went out, the simulated time they
are stamped with, and whether a fault changed them) and, once per step, waits
on the wall clock (``[run].lockstep_timeout_s``) for the answers owed.
"""
from __future__ import annotations

import time
from typing import Callable, Protocol

import can

from .. import errors
from ..canbus import codec, ids

D = ids.DataTypeId


class RunAborted(errors.RunAborted):
    """The run cannot go on (controller crash or silence, FMU error, interruption)."""


class ControllerAnswers:
    """How many esc.RawCommand answers the controller owes, by the contract (docs/controller.md):

    * one for every ahrs.Solution that reaches it, stamped with the sample's time (a
      message a fault changed counts as it decodes: see :meth:`Lockstep.sent`);
    * while the AHRS is timed out (no sample for more than ``timeout_s`` of simulated
      time, "now" being the latest timestamp of any PilotSetpoint or ahrs.Solution),
      one for every PilotSetpoint, stamped "now";
    * at most one per simulated instant.

    Fed with every transfer that reaches the bus, in bus order, with the simulated time
    ``sent_s`` it is stamped with (the restbus stamps int(round(t * 1e6)) us).
    """

    def __init__(self, timeout_s: float):
        self.timeout_s = timeout_s
        self.owed = 0
        self._now_s: float | None = None
        self._start_s: float | None = None
        self._ahrs_s: float | None = None
        self._answered_s: float | None = None

    def arrived(self, data_type_id: int, sent_s: float) -> None:
        if data_type_id == D.AHRS_SOLUTION:
            stamp = int(round(sent_s * 1e6)) * 1e-6
            self._advance(stamp)                          # 0 us is read as t = 0 s here
            self._ahrs_s = stamp
            self._answer(stamp)
        elif data_type_id == D.PILOT_SETPOINT:
            usec = int(round(sent_s * 1e6))
            if usec:                                      # 0 us is Timestamp.UNKNOWN for a setpoint
                self._advance(usec * 1e-6)
            seen = self._ahrs_s if self._ahrs_s is not None else self._start_s
            if self._now_s is not None and self._now_s - seen > self.timeout_s:
                self._answer(self._now_s)

    def _advance(self, stamp: float) -> None:
        self._now_s = stamp if self._now_s is None else max(self._now_s, stamp)
        if self._start_s is None:
            self._start_s = stamp

    def _answer(self, stamp: float) -> None:
        if stamp != self._answered_s:
            self._answered_s = stamp
            self.owed += 1

    def take(self) -> int:
        """Answers owed for what arrived since the last call."""
        owed, self.owed = self.owed, 0
        return owed


class Process(Protocol):
    """What the wait needs of the controller process (None: no process of ours)."""

    def exit_code(self) -> int | None: ...


def is_answer(transfer: codec.Transfer) -> bool:
    """The controller's esc.RawCommand: the lockstep barrier (sent last for a sample)."""
    return transfer.data_type_id == D.ESC_RAW_COMMAND and transfer.source_node_id == ids.NodeId.CONTROLLER


class Lockstep:
    """The answer book of one run and the wait for its answers (see the module docstring)."""

    def __init__(self, sensor_timeout_s: float, timeout_s: float):
        self.answers = ControllerAnswers(sensor_timeout_s)
        self.timeout_s = timeout_s
        self._decoder = codec.Reassembler(warn=False)       # what the controller makes of changed frames

    # ------------------------------------------------------------------ fed by the port
    def sent(self, frames: list[can.Message], sent_s: float, intact: bool) -> None:
        """One transfer went out: the transfer as encoded (stamped ``sent_s``), or, for frames a
        fault changed, what they decode to: nothing when a transfer CRC catches the change, the
        changed message (its own timestamp) when none can (a single-frame transfer: every
        message on CAN FD)."""
        if intact:
            self.answers.arrived((frames[0].arbitration_id >> 8) & 0xFFFF, sent_s)
            return
        transfer = None
        for frame in frames:
            transfer = self._decoder.feed(frame) or transfer
        stamp = getattr(transfer.payload, "timestamp", None) if transfer is not None else None
        if stamp is not None:
            self.answers.arrived(transfer.data_type_id, stamp.usec * 1e-6)

    def owed(self) -> int:
        """How many RawCommands the controller owes for what went out since the last call."""
        return self.answers.take()

    # ------------------------------------------------------------------ the wait
    def await_answer(self, port, deliver: Callable[[codec.Transfer, float], object],
                     controller: Process | None, t: float) -> None:
        """Block until the controller's RawCommand for the sample at ``t``; every transfer that
        arrives meanwhile goes to ``deliver(transfer, t)`` (the restbus), the answer too."""
        timeout_s = self.timeout_s
        deadline = time.monotonic() + timeout_s
        while True:
            transfer = port.receive(0.05)
            if transfer is not None:
                deliver(transfer, t)
                if is_answer(transfer):
                    return
            # checked whatever arrived: steady traffic without the answer must not disable the timeout
            if controller is not None and controller.exit_code() is not None:
                raise RunAborted(f"the controller exited with status {controller.exit_code()} at t = {t:.2f} s "
                                 f"(see controller.log)")
            if time.monotonic() > deadline:
                raise RunAborted(f"the controller did not answer the sensor sample at t = {t:.2f} s "
                                 f"within {timeout_s:g} s (lockstep timeout){port.overload_note()}")
