"""Applying a scenario's faults on simulated time, and noting how the controller reacts.

Each fault kind of :mod:`bench.scenario.faults` has an :class:`Effect`,
registered by kind in :data:`EFFECTS`:

* bus faults act on the frames the bench sends, as a faulty harness would,
  through :attr:`BenchPort.tx_filters` (:meth:`Effect.frames`);
* device faults set the restbus seams (:meth:`Effect.seams`): while several
  faults hold the same seam, the one started last wins, and the seam goes back
  to its healthy value when none holds it;
* one-off faults act once at their start (:meth:`Effect.start`): the gripper
  lets go, the controller process is killed or frozen.

Random choices (which frame drops, which bit flips) come from streams spawned
from the run's seeded generator, one per fault, so a faulty run repeats exactly
and a fault never shifts the sensor noise of the run.

The injector writes ``fault_start``/``fault_end`` events, and a
:class:`ControllerWatch` on the bus writes ``controller_health`` and
``controller_mode`` events when the controller's NodeStatus health or its
ControllerStatus mode change: the evidence of the reaction, in summary.json and
the report.
"""
from __future__ import annotations

import signal
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import can
import numpy as np

from ..canbus import codec, ids
from ..scenario import faults as kinds
from ..scenario.faults import Fault

D = ids.DataTypeId
NODE_BY_NAME = {name: ids.NodeId[name.upper()] for name in kinds.NODES}    # "esc1" -> NodeId.ESC1

Seam = tuple[str, Any]     # (restbus attribute, key): ("rpm_override", 0) is thruster 1; key None: the attribute
#: The restbus fault seams and their healthy values.
HEALTHY: dict[str, Any] = {"rpm_override": None, "esc_error_rate": 0.0, "sensor_mode": "ok", "sensor_bias": 0.0,
                           "gripper_fail_close": False}


def _write_seam(restbus, seam: Seam, value: Any) -> None:
    attribute, key = seam
    if key is None:
        setattr(restbus, attribute, value)
    else:
        getattr(restbus, attribute)[key] = value


# ---------------------------------------------------------------------- effects
class Effect:
    """What one declared fault does to the run while it is active (base: nothing)."""

    def __init__(self, fault: Fault, injector: "FaultInjector", rng: np.random.Generator):
        self.fault = fault
        self.injector = injector
        self.rng = rng

    def seams(self) -> dict[Seam, Any]:
        """Restbus seams held while active: {(seam, key): value}."""
        return {}

    def start(self, t: float) -> None:
        """Once, when the fault starts at simulated time ``t`` (s)."""

    def stop(self, t: float) -> None:
        """Once, when it ends."""

    def frames(self, t: float, node_id: int, frames: list[can.Message]) -> list[can.Message]:
        """While active: the frames of one transfer the bench sends as ``node_id``, after this fault."""
        return frames

    def due(self, t: float, everything: bool = False) -> list["Held"]:
        """While active: transfers held back whose time has come at ``t``."""
        return []


EFFECTS: dict[type[Fault], type[Effect]] = {}


def effect_of(kind: type[Fault]):
    """Class decorator: the :class:`Effect` of fault ``kind``."""
    def register(cls: type[Effect]) -> type[Effect]:
        EFFECTS[kind] = cls
        return cls
    return register


@effect_of(kinds.BusDrop)
class DropFrames(Effect):
    def frames(self, t, node_id, frames):
        kept = [f for f in frames if self.rng.random() >= self.fault.rate]
        self.injector.count("frames_dropped", len(frames) - len(kept))
        return kept


@effect_of(kinds.BusCorrupt)
class CorruptFrames(Effect):
    def frames(self, t, node_id, frames):
        return [self._corrupt(f) if self.rng.random() < self.fault.rate else f for f in frames]

    def _corrupt(self, frame: can.Message) -> can.Message:
        """Flip one random bit of one payload byte (never the tail byte)."""
        data = bytearray(frame.data)
        if len(data) < 2:
            return frame
        data[int(self.rng.integers(0, len(data) - 1))] ^= 1 << int(self.rng.integers(0, 8))
        self.injector.count("frames_corrupted")
        return can.Message(arbitration_id=frame.arbitration_id, is_extended_id=True, is_fd=frame.is_fd,
                           bitrate_switch=frame.bitrate_switch, data=bytes(data))


@effect_of(kinds.NodeSilent)
class SilenceNode(Effect):
    def frames(self, t, node_id, frames):
        if node_id != NODE_BY_NAME[self.fault.node]:
            return frames
        self.injector.count("frames_silenced", len(frames))
        return []


@dataclass
class Held:
    """A transfer a delay fault holds back: sent at ``sent_s``, due at ``due_s`` (s)."""
    due_s: float
    sent_s: float
    frames: list
    intact: bool                 # as encoded: nothing dropped or changed before the delay


@effect_of(kinds.BusDelay)
class DelayFrames(Effect):
    """Holds every transfer back by ``delay_s``, first in first out; what is still held when
    the fault ends goes out at once (the link is back)."""

    def __init__(self, fault, injector, rng):
        super().__init__(fault, injector, rng)
        self.held: list[Held] = []

    def frames(self, t, node_id, frames):
        if frames:
            self.held.append(Held(t + self.fault.delay_s, t, frames, self.injector.intact(frames)))
            self.injector.count("transfers_delayed")
        return []

    def due(self, t: float, everything: bool = False) -> list[Held]:
        """Transfers whose delay is over at ``t`` (all of them if ``everything``)."""
        n = len(self.held) if everything else next((i for i, h in enumerate(self.held) if h.due_s > t + 1e-9),
                                                   len(self.held))
        out, self.held = self.held[:n], self.held[n:]
        return out

    def stop(self, t):
        self.injector.release(self.due(t, everything=True))


#: Device faults: the restbus seams each one holds while active, {(seam, key): value}.
DEVICE_FAULTS: dict[type[Fault], Callable[[Any], dict[Seam, Any]]] = {
    kinds.EscDead: lambda f: {("rpm_override", f.index - 1): 0.0},
    kinds.EscStuck: lambda f: {("rpm_override", f.index - 1): f.rpm},
    kinds.EscErrors: lambda f: {("esc_error_rate", f.index - 1): f.rate_per_s},
    kinds.SensorDropout: lambda f: {("sensor_mode", f.sensor): "dropout"},
    kinds.SensorFreeze: lambda f: {("sensor_mode", f.sensor): "freeze"},
    kinds.SensorBias: lambda f: {("sensor_bias", f.sensor): f.bias},
    kinds.GripperFailClose: lambda f: {("gripper_fail_close", None): True},
}


class HoldSeams(Effect):
    def seams(self):
        return DEVICE_FAULTS[type(self.fault)](self.fault)


for _kind in DEVICE_FAULTS:
    effect_of(_kind)(HoldSeams)


@effect_of(kinds.GripperOpen)
class GripperLetsGo(Effect):
    """Opens at the start and stays open while active (close commands are ignored)."""

    def seams(self):
        return {("gripper_fail_close", None): True}

    def start(self, t):
        self.injector.restbus.force_gripper_open()


@effect_of(kinds.ControllerKill)
class KillController(Effect):
    def start(self, t):
        self.injector.signal_controller(signal.SIGKILL, t)


@effect_of(kinds.ControllerHang)
class FreezeController(Effect):
    def start(self, t):
        self.injector.signal_controller(signal.SIGSTOP, t)

    def stop(self, t):
        self.injector.signal_controller(signal.SIGCONT, t)


# ---------------------------------------------------------------------- lockstep
class ControllerAnswers:
    """How many esc.RawCommand answers the controller owes, by its contract (bench/controller/app.py):

    * one for every ahrs.Solution that reaches it, stamped with the sample's time (a
      message a fault changed counts as it decodes: see ``FaultInjector._arrive``);
    * while the AHRS is timed out (no sample for more than ``timeout_s`` of simulated
      time, "now" being the latest timestamp of any PilotSetpoint or ahrs.Solution),
      one for every PilotSetpoint, stamped "now";
    * at most one per simulated instant.

    The master waits for exactly that many (the lockstep barrier), so that a failsafe
    reply is applied at the step it answers, whatever the machine load.  Fed with
    every transfer that reaches the bus, in bus order, with the simulated time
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
        usec = int(round(sent_s * 1e6))
        if data_type_id == D.AHRS_SOLUTION:
            self._advance(usec * 1e-6)                    # 0 us is read as t = 0 s here
            self._ahrs_s = usec * 1e-6
            self._answer(self._ahrs_s)
        elif data_type_id == D.PILOT_SETPOINT:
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


def controller_sensor_timeout_s(scenario=None) -> float:
    """The controller's AHRS timeout (s): ``sensor_timeout_s`` of the scenario's
    ``[run] controller_config`` (relative to the scenario file), or of its defaults."""
    from ..controller.config import load_config
    config = scenario.path.parent / scenario.run.controller_config \
        if scenario is not None and scenario.run.controller_config else None
    return load_config(config).sensor_timeout_s


# ---------------------------------------------------------------------- injector
class FaultInjector:
    """``apply(t)`` once per step before the restbus publishes, ``answers_owed()`` after.

    Every transfer the bench sends passes through :meth:`_filter` (the bus faults act
    there), so that the injector can tell the master how many answers the controller
    owes (:class:`ControllerAnswers`).  Fault and reaction events are appended to
    ``events`` and the fault counters are kept in ``counters["faults"]`` (pass the run
    record's, so that they reach summary.json even when the run aborts).
    """

    def __init__(self, faults: Sequence[Fault], port, restbus, rng: np.random.Generator, *,
                 events: list[dict] | None = None, counters: dict | None = None,
                 failsafe_timeout_s: float | None = None):
        self.faults = tuple(faults)
        self.port = port
        self.restbus = restbus
        self.events: list[dict] = [] if events is None else events
        self.counters: dict[str, int] = {}
        if counters is not None:
            counters["faults"] = self.counters
        self.controller = None          # set by the master when it starts one
        streams = rng.spawn(len(self.faults)) if self.faults else []
        self.effects = [EFFECTS[type(f)](f, self, s) for f, s in zip(self.faults, streams)]
        self.answers = ControllerAnswers(controller_sensor_timeout_s() if failsafe_timeout_s is None
                                         else failsafe_timeout_s)
        self._active: list[Effect] = []  # in the order they started
        self._released: list[Held] = []
        self._t = 0.0
        self._original: list[can.Message] | None = None   # the transfer being filtered, as encoded
        self._decoder = codec.Reassembler(warn=False)       # what the controller makes of changed frames
        self.watch = ControllerWatch(self.events, clock=lambda: self._t)
        port.listeners.append(self.watch)
        port.tx_filters.append(self._filter)

    # ------------------------------------------------------------------ per step
    def apply(self, t: float) -> None:
        """Switch faults on and off at time ``t`` (s); send the held transfers that are due."""
        self._t = t
        changed = False
        for effect in self.effects:
            on = effect.fault.active(t)
            if on and effect not in self._active:
                self._active.append(effect)
                self._event(t, "fault_start", effect.fault)
                effect.start(t)
                changed = True
            elif not on and effect in self._active:
                self._active.remove(effect)
                self._event(t, "fault_end", effect.fault)
                effect.stop(t)
                changed = True
        if changed:
            self._write_seams()
        for effect in self._active:
            self.release(effect.due(t))
        released, self._released = self._released, []
        for held in released:
            self.port.send_raw(held.frames)
            self._arrive(held.frames, held.sent_s, held.intact)

    def answers_owed(self) -> int:
        """How many RawCommands the controller owes for what went out since the last call."""
        return self.answers.take()

    def release(self, transfers: list[Held]) -> None:
        """Queue held transfers to go out in this step's :meth:`apply`."""
        self._released.extend(transfers)

    def count(self, name: str, n: int = 1) -> None:
        if n:
            self.counters[name] = self.counters.get(name, 0) + n

    def _write_seams(self) -> None:
        """Every seam a fault may hold back to healthy, then the active faults' values, oldest first."""
        for effect in self.effects:
            for seam in effect.seams():
                _write_seam(self.restbus, seam, HEALTHY[seam[0]])
        for effect in self._active:
            for seam, value in effect.seams().items():
                _write_seam(self.restbus, seam, value)

    def signal_controller(self, sig: int, t: float) -> None:
        if self.controller is None:
            self.events.append({"time_s": round(t, 6), "kind": "fault_skipped",
                                "detail": f"no controller process to send {signal.Signals(sig).name}"})
            return
        self.controller.signal(sig)

    def _event(self, t: float, kind: str, fault: Fault) -> None:
        self.events.append({"time_s": round(t, 6), "kind": kind, "detail": describe(fault)})

    # ------------------------------------------------------------------ frames
    def intact(self, frames: list[can.Message]) -> bool:
        """True if ``frames`` are the transfer being filtered as encoded (no frame lost or changed)."""
        original = self._original
        return original is not None and len(frames) == len(original) and all(a is b for a, b in zip(frames, original))

    def _filter(self, t: float, node_id: int, frames: list[can.Message]) -> list[can.Message]:
        self._original = original = frames
        for effect in self._active:
            frames = effect.frames(t, node_id, frames)
        if frames:
            self._arrive(frames, t, self.intact(frames))
        self._original = None
        return frames

    def _arrive(self, frames: list[can.Message], sent_s: float, intact: bool) -> None:
        """Tell the answer book what the controller will get from ``frames``: the transfer as sent
        (stamped ``sent_s``), or, for frames a fault changed, what they decode to: nothing when a
        transfer CRC catches the change, the changed message (its own timestamp) when none can
        (a single-frame transfer: every message on CAN FD)."""
        if intact:
            self.answers.arrived(_data_type_id(frames), sent_s)
            return
        transfer = None
        for frame in frames:
            transfer = self._decoder.feed(frame) or transfer
        stamp = getattr(transfer.payload, "timestamp", None) if transfer is not None else None
        if stamp is not None:
            self.answers.arrived(transfer.data_type_id, stamp.usec * 1e-6)


def _data_type_id(frames: list[can.Message]) -> int:
    return (frames[0].arbitration_id >> 8) & 0xFFFF


def describe(fault: Fault) -> str:
    """``kind (param=value, ...) from start_s for duration_s``: one readable line per fault."""
    params = {k: v for k, v in vars(fault).items() if k not in ("start_s", "duration_s")}
    text = fault.kind + (" (" + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                          for k, v in params.items()) + ")" if params else "")
    text += f" from {fault.start_s:g} s"
    if fault.duration_s != float("inf"):
        text += f" for {fault.duration_s:g} s"
    return text


# ---------------------------------------------------------------------- reaction
def _constants(data_type_id: int, prefix: str) -> dict[int, str]:
    """{value: NAME} of a DSDL type's constants starting with ``prefix`` (the DSDL is their one definition)."""
    return {int(c.value): c.name[len(prefix):] for c in codec.data_type(data_type_id).constants
            if c.name.startswith(prefix)}


class ControllerWatch(can.Listener):
    """Notes the controller's reaction on simulated time, from its frames on the bus: the
    health of its NodeStatus and the mode of its ControllerStatus.

    Appends ``controller_health`` / ``controller_mode`` events (``"OK -> WARNING"``) to
    ``events``, stamped with ``clock()`` (s of simulated time).
    """

    def __init__(self, events: list[dict], clock: Callable[[], float]):
        self.events = events
        self.clock = clock
        self.state: dict[str, str] = {}
        controller = int(ids.NodeId.CONTROLLER)
        health, mode = _constants(D.NODE_STATUS, "HEALTH_"), _constants(D.CONTROLLER_STATUS, "MODE_")
        self._watched = {(int(D.NODE_STATUS) << 8) | controller: ("controller_health", lambda m: health.get(m.health, "?")),
                         (int(D.CONTROLLER_STATUS) << 8) | controller: ("controller_mode", lambda m: mode.get(m.mode, "?"))}
        self._reassembler = codec.Reassembler()

    def on_message_received(self, msg: can.Message) -> None:
        watched = self._watched.get(msg.arbitration_id & 0xFFFFFF) if msg.is_extended_id else None
        if watched is None:
            return
        transfer = self._reassembler.feed(msg)
        if transfer is None:
            return
        kind, read = watched
        value, before = read(transfer.payload), self.state.get(kind)
        if value != before:
            self.state[kind] = value
            self.events.append({"time_s": round(self.clock(), 6), "kind": kind,
                                "detail": value if before is None else f"{before} -> {value}"})
