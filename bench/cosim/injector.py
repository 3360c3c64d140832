"""Applying a scenario's faults on simulated time, and noting how the controller reacts.

Each fault kind of :mod:`bench.scenario.faults` has an :class:`Effect`,
registered by kind in :data:`EFFECTS`:

* bus faults act on the frames the bench sends, as a faulty harness would,
  through :attr:`BenchPort.tx_filters` (:meth:`Effect.frames`);
* device faults target a node (``fault.node_id``) and call its typed fault
  hooks (:meth:`Effect.hold` while active, :meth:`Effect.heal` after): while
  several faults hold the same hook, the one started last wins, and the hook goes
  back to healthy when none holds it; a fault of a node the bench does not
  emulate (real hardware in its place) is skipped, with a ``fault_skipped`` event;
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
from typing import Callable, Sequence

import can
import numpy as np

from ..canbus import codec, ids
from ..devices.sensors import SensorMode
from ..events import EventLog
from ..scenario import faults as kinds
from ..scenario.faults import Fault

D = ids.DataTypeId


# ---------------------------------------------------------------------- effects
class Effect:
    """What one declared fault does to the run while it is active (base: nothing)."""

    def __init__(self, fault: Fault, injector: "FaultInjector", rng: np.random.Generator):
        self.fault = fault
        self.injector = injector
        self.rng = rng

    def hold(self) -> None:
        """While active (again after any other fault started or ended): set the node's fault hooks."""

    def heal(self) -> None:
        """Set the hooks :meth:`hold` sets back to healthy."""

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
        if node_id != self.fault.node_id:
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


class DeviceEffect(Effect):
    """A fault of one emulated node (``fault.node_id``): ``node`` is None when the bench does not
    emulate it (real hardware on the bus), and then the fault does nothing."""

    def __init__(self, fault, injector, rng):
        super().__init__(fault, injector, rng)
        self.node = injector.restbus.node(fault.node_id)

    def start(self, t):
        if self.node is None:
            self.injector.events.add(round(t, 6), "fault_skipped",
                                     f"node {ids.node_name(self.fault.node_id)} is not emulated")

    def hold(self):
        if self.node is not None:
            self.set(self.node, True)

    def heal(self):
        if self.node is not None:
            self.set(self.node, False)

    def set(self, node, faulty: bool) -> None:
        """Set the node's hook to the fault's value (``faulty``) or to healthy."""


@effect_of(kinds.EscDead)
@effect_of(kinds.EscStuck)
class ForceRotor(DeviceEffect):
    def set(self, esc, faulty):
        esc.force_rpm((0.0 if isinstance(self.fault, kinds.EscDead) else self.fault.rpm) if faulty else None)


@effect_of(kinds.EscErrors)
class RaiseEscErrors(DeviceEffect):
    def set(self, esc, faulty):
        esc.set_error_rate(self.fault.rate_per_s if faulty else 0.0)


@effect_of(kinds.SensorDropout)
class SilenceSensor(DeviceEffect):
    def set(self, sensor, faulty):
        sensor.mode = SensorMode.DROPOUT if faulty else SensorMode.OK


@effect_of(kinds.SensorFreeze)
class FreezeSensor(DeviceEffect):
    def set(self, sensor, faulty):
        sensor.mode = SensorMode.FREEZE if faulty else SensorMode.OK


@effect_of(kinds.SensorBias)
class BiasSensor(DeviceEffect):
    def set(self, sensor, faulty):
        sensor.bias = self.fault.bias if faulty else 0.0


@effect_of(kinds.GripperFailClose)
class GripperStaysOpen(DeviceEffect):
    def set(self, gripper, faulty):
        gripper.fail_to_close = faulty


@effect_of(kinds.GripperOpen)
class GripperLetsGo(GripperStaysOpen):
    """Opens at the start and stays open while active (close commands are ignored)."""

    def start(self, t):
        super().start(t)
        if self.node is not None:
            self.node.open_spontaneously()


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


# ---------------------------------------------------------------------- injector
class FaultInjector:
    """``apply(t)`` once per step before the restbus publishes.

    The bus faults act on every transfer the bench sends (:meth:`_filter`, a tx filter
    of the port, installed only when the scenario has bus faults).  Fault and reaction
    events go to ``events`` (the run's log), the controller's reactions stamped with
    ``clock()`` (s of simulated time: the run's :class:`~bench.cosim.clock.SimClock`); the
    fault counters are :attr:`counters` (summary.json ``counters.faults``).
    """

    def __init__(self, faults: Sequence[Fault], port, restbus, rng: np.random.Generator,
                 clock: Callable[[], float], *, events: EventLog | None = None):
        self.faults = tuple(faults)
        self.port = port
        self.restbus = restbus
        self.events = EventLog() if events is None else events
        self.counters: dict[str, int] = {}
        self.controller = None          # set by the master when it starts one
        streams = rng.spawn(len(self.faults)) if self.faults else []
        self.effects = [EFFECTS[type(f)](f, self, s) for f, s in zip(self.faults, streams)]
        self._active: list[Effect] = []  # in the order they started
        self._released: list[Held] = []
        self._original: list[can.Message] | None = None   # the transfer being filtered, as encoded
        self.watch = ControllerWatch(self.events, clock=clock)
        port.listeners.append(self.watch)
        if any(type(e).frames is not Effect.frames for e in self.effects):
            port.tx_filters.append(self._filter)

    # ------------------------------------------------------------------ per step
    def apply(self, t: float) -> None:
        """Switch faults on and off at time ``t`` (s); send the held transfers that are due."""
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
            self._hold()
        for effect in self._active:
            self.release(effect.due(t))
        released, self._released = self._released, []
        for held in released:
            self.port.send_raw(held.frames, held.sent_s, held.intact)

    def release(self, transfers: list[Held]) -> None:
        """Queue held transfers to go out in this step's :meth:`apply`."""
        self._released.extend(transfers)

    def count(self, name: str, n: int = 1) -> None:
        if n:
            self.counters[name] = self.counters.get(name, 0) + n

    def _hold(self) -> None:
        """Every hook a fault may hold back to healthy, then the active faults' values, oldest first."""
        for effect in self.effects:
            effect.heal()
        for effect in self._active:
            effect.hold()

    def signal_controller(self, sig: int, t: float) -> None:
        if self.controller is None:
            self.events.add(round(t, 6), "fault_skipped", f"no controller process to send {signal.Signals(sig).name}")
            return
        self.controller.signal(sig)

    def _event(self, t: float, kind: str, fault: Fault) -> None:
        self.events.add(round(t, 6), kind, describe(fault))

    # ------------------------------------------------------------------ frames
    def intact(self, frames: list[can.Message]) -> bool:
        """True if ``frames`` are the transfer being filtered as encoded (no frame lost or changed)."""
        original = self._original
        return original is not None and len(frames) == len(original) and all(a is b for a, b in zip(frames, original))

    def _filter(self, t: float, node_id: int, frames: list[can.Message]) -> list[can.Message]:
        self._original = frames
        for effect in self._active:
            frames = effect.frames(t, node_id, frames)
        self._original = None
        return frames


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

    def __init__(self, events: EventLog, clock: Callable[[], float]):
        self.events = events
        self.clock = clock
        self.state: dict[str, str] = {}
        controller = int(ids.NodeId.CONTROLLER)
        health, mode = _constants(D.NODE_STATUS, "HEALTH_"), _constants(D.CONTROLLER_STATUS, "MODE_")
        self._watched = {(int(D.NODE_STATUS) << 8) | controller:
                         ("controller_health", lambda m: health.get(m.health, "?")),
                         (int(D.CONTROLLER_STATUS) << 8) | controller:
                         ("controller_mode", lambda m: mode.get(m.mode, "?"))}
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
            self.events.add(round(self.clock(), 6), kind, value if before is None else f"{before} -> {value}")
