"""Lockstep: what the controller owes the bench for a step, and the wait for it.

The bench relies on the controller contract (docs/controller.md) and on nothing
else of the controller: the answer rule of :class:`ControllerAnswers` is the
contract's, and its one timing value, the failsafe timeout, is the scenario's
``[run].sensor_timeout_s`` (the contract requires it of any controller).

:class:`Lockstep` is fed by the port with every transfer it puts on the bus
(``BenchPort.on_sent``: the frames as they went out, the simulated time they
are stamped with, and whether a fault changed them) and, once per step, waits
on the wall clock (``[run].lockstep_timeout_s``) for the answers owed.

Identity on the bus: the answer to a sample is the first esc.RawCommand from
node 10 received *after* the sample, i.e. after the sample's own frames came
back to the bench's socket (the echo marks the moment the controller could have
it; a bus without echoes marks nothing).  The kernel does not deliver a multicast
datagram to all the sockets of the group at once: the controller's socket can
get the sample, and its answer reach the bench's socket, before the sample's
echo does (rarely: a virtual CPU stopped in the middle of the delivery on a loaded
machine).  So one RawCommand
that comes before the echo is held: it is the answer if the echo comes and no
other RawCommand follows it within ``AHEAD_GRACE_S`` (counted in
``ahead_of_echo``, summary.json ``counters.answers_ahead_of_echo``); a second one
before the echo, or one after it, makes the held one a conflict.  Any other
RawCommand from node 10 (one before the sample, or more than one per sample), and
any frame with one of the bench's node ids that the bench did not send (another
bench on the group), is a node-id conflict: never an answer, never delivered,
counted per node (``conflicts``, summary.json ``counters.node_id_conflicts``), an
event, one warning line per node, and a built-in bound that fails the run
(:mod:`bench.cosim.verdict`): a test of a controller under a rogue node is not a
valid test.

On a bus that echoes nothing (python-can's ``slcan``, SocketCAN without
``receive_own_messages``) every RawCommand read after the sample was sent is after
it; what arrived after the answer is read before the next sample goes out
(:meth:`Lockstep.settle`), so a surplus RawCommand is a conflict there instead of
the next sample's answer.  In real time (:meth:`Lockstep.paced`) nothing is waited
for: each RawCommand from node 10 takes one of the answers that fell due before it
arrived, and one beyond them is a conflict.
"""
from __future__ import annotations

import collections
import logging
import time
from typing import Callable, Protocol

import can

from ..canbus import codec, ids
from ..canbus.ids import is_answer
from ..errors import RunAborted
from ..events import EventLog

D = ids.DataTypeId
log = logging.getLogger(__name__)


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


class Lockstep:
    """The answer book of one run and the wait for its answers (see the module docstring)."""

    #: s of wall clock after a sample's echo for another RawCommand to show that the one held, which
    #: came before the echo, was not the answer (the controller answers within a millisecond on an idle
    #: machine; a held rogue frame taken for a later answer makes that answer a conflict at the next step).
    AHEAD_GRACE_S = 0.05

    def __init__(self, sensor_timeout_s: float, timeout_s: float):
        self.answers = ControllerAnswers(sensor_timeout_s)
        self.timeout_s = timeout_s
        self._decoder = codec.Reassembler(warn=False)       # what the controller makes of changed frames
        self._port = None
        self._events = EventLog()
        #: the answers owed, oldest first: (port.frames_sent, wall-clock time.time()) when each fell due
        self._marks: collections.deque[tuple[int, float]] = collections.deque()
        self.conflicts: dict[int, int] = {}                 # node id -> frames claiming it that were not its
        self.ahead_of_echo = 0                              # answers taken that came before their sample's echo
        self._waited = False                                # an answer was waited for (after its echo, if any)

    def attach(self, port, events: EventLog) -> None:
        """Follow what ``port`` (a BenchPort) sends and the conflicts it sees; events go to ``events``."""
        self._port, self._events = port, events
        port.on_sent.append(self.sent)
        port.on_conflict.append(self.conflict)

    def conflict(self, node_id: int, what: str) -> None:
        """A frame claiming ``node_id`` that is not that node's: counted; the first one an event and a warning."""
        node_id = int(node_id)
        self.conflicts[node_id] = self.conflicts.get(node_id, 0) + 1
        if self.conflicts[node_id] == 1:
            t = self._port.clock() if self._port is not None else 0.0
            detail = f"node {node_id}: {what}"
            self._events.add(t, "node_id_conflict", detail)
            log.warning("node-id conflict at t = %.2f s: %s; the run fails (another node on the bus claims the "
                        "node id: a test under a rogue node is not valid)", t, detail)

    # ------------------------------------------------------------------ fed by the port
    def sent(self, frames: list[can.Message], sent_s: float, intact: bool) -> None:
        """One transfer went out: the transfer as encoded (stamped ``sent_s``), or, for frames a
        fault changed, what they decode to: nothing when a transfer CRC catches the change, the
        changed message (its own timestamp) when none can (a single-frame transfer: every
        message on CAN FD)."""
        before = self.answers.owed
        if intact:
            self.answers.arrived((frames[0].arbitration_id >> 8) & 0xFFFF, sent_s)
        else:
            transfer = None
            for frame in frames:
                transfer = self._decoder.feed(frame) or transfer
            stamp = getattr(transfer.payload, "timestamp", None) if transfer is not None else None
            if stamp is not None:
                self.answers.arrived(transfer.data_type_id, stamp.usec * 1e-6)
        if self._port is not None and self.answers.owed != before:
            self._marks.extend([(self._port.frames_sent, time.time())] * (self.answers.owed - before))

    def unowed(self, deliver: Callable[[codec.Transfer, float], object]) -> Callable[[codec.Transfer, float], object]:
        """``deliver`` for when no answer is owed (the start-up handshake, a lockstep step without
        a sample): a RawCommand from node 10 then answers nothing (a conflict, not delivered)."""
        def screened(transfer: codec.Transfer, t: float):
            if is_answer(transfer):
                self.conflict(ids.NodeId.CONTROLLER, "an esc.RawCommand when no sample was owed an answer")
                return None
            return deliver(transfer, t)
        return screened

    def paced(self, deliver: Callable[[codec.Transfer, float], object]) -> Callable[[codec.Transfer, float], object]:
        """``deliver`` for a real-time step, where nothing is waited for: a RawCommand from node 10 takes the
        oldest answer owed that fell due before it arrived (its time stamp: the kernel's, on a socket),
        with ``AHEAD_GRACE_S`` for the bench's own delay in noting a sample it sent; one with no such
        answer owed (a rogue node, a second bench, a second answer) is a conflict, not delivered.  The
        time stamps keep the rule whatever the bench's delay in reading.  An answer not given within
        ``timeout_s`` is no longer owed (the controller skipped that sample: the real-time watch judges
        its silence)."""
        self.answers.take()
        owed, grace, timeout_s = self._marks, self.AHEAD_GRACE_S, self.timeout_s

        def screened(transfer: codec.Transfer, now: float):
            if is_answer(transfer):
                arrived = transfer.timestamp
                while owed and owed[0][1] < arrived - timeout_s:
                    owed.popleft()
                if not owed or owed[0][1] > arrived + grace:
                    self.conflict(ids.NodeId.CONTROLLER, "an esc.RawCommand that answers no sample (more "
                                  "RawCommands than samples sent before it, in real time)")
                    return None
                owed.popleft()
            return deliver(transfer, now)
        return screened

    def settle(self, port, deliver: Callable[[codec.Transfer, float], object], t: float) -> None:
        """After the answers owed at ``t`` and before the next sample goes out, on a bus that echoes
        nothing (a serial adapter, SocketCAN without its own frames): read what came since the answer.
        A RawCommand there answers no sample, so it is a conflict (on such a bus nothing else marks the
        moment a sample reached the bus: without this, a surplus RawCommand would be taken for the next
        sample's answer)."""
        if self._waited and port.echoed_through() is None:      # an answer taken, and no echo before it
            screened, deadline = self.unowed(deliver), time.monotonic() + self.AHEAD_GRACE_S
            while time.monotonic() < deadline and (transfer := port.receive(0.0)) is not None:
                screened(transfer, t)                            # (a flood does not hold the step)

    def _not_an_answer(self) -> None:
        self.conflict(ids.NodeId.CONTROLLER, "an esc.RawCommand that answers no sample (sent before "
                      "the sample reached the bus, or a second one for a sample)")

    @staticmethod
    def _after(port, mark: int) -> bool:
        """Whether the frames sent up to number ``mark`` came back to the port (True on a bus without echoes)."""
        echoed = port.echoed_through()
        return echoed is None or echoed >= mark

    def owed(self) -> int:
        """How many RawCommands the controller owes for what went out since the last call."""
        return self.answers.take()

    # ------------------------------------------------------------------ the wait
    def await_answer(self, port, deliver: Callable[[codec.Transfer, float], object],
                     controller: Process | None, t: float) -> None:
        """Block until the controller's RawCommand for the sample at ``t``; every transfer that
        arrives meanwhile goes to ``deliver(transfer, t)`` (the restbus), the answer too."""
        timeout_s = self.timeout_s
        self._waited = True
        deadline = time.monotonic() + timeout_s
        mark = self._marks.popleft()[0] if self._marks else 0
        held, echoed_at = None, None              # a RawCommand ahead of the echo; when the echo was seen
        while True:
            transfer = port.receive(0.05)
            if transfer is not None:
                if not is_answer(transfer):
                    deliver(transfer, t)
                elif self._after(port, mark):
                    if held is not None:
                        self._not_an_answer()
                    deliver(transfer, t)
                    return
                elif held is None:
                    held = transfer
                else:
                    self._not_an_answer()
            if held is not None and self._after(port, mark):
                if echoed_at is None:
                    echoed_at = time.monotonic()
                if time.monotonic() - echoed_at >= self.AHEAD_GRACE_S:
                    self.ahead_of_echo += 1
                    deliver(held, t)
                    return
            # checked whatever arrived: steady traffic without the answer must not disable the timeout
            if controller is not None and controller.exit_code() is not None:
                raise RunAborted(f"the controller exited with status {controller.exit_code()} at t = {t:.2f} s "
                                 f"(see controller.log)")
            if time.monotonic() > deadline:
                raise RunAborted(f"the controller did not answer the sensor sample at t = {t:.2f} s "
                                 f"within {timeout_s:g} s (lockstep timeout){port.overload_note()}")
