"""Emulated DroneCAN thruster ESC (T200 motor), and the bench side of real-ESC mode.

:class:`EscModel` turns ``esc.RawCommand`` into rotor speed: the T200 curve
(:mod:`bench.t200`), a dead time, a first-order lag and AP_Periph's command
timeout, and reports ``esc.Status``; its fault hooks are :meth:`EscModel.force_rpm`
and :meth:`EscModel.set_error_rate`.  Its supply voltage is ``[esc].voltage`` unless a supply
model (``[pool.power]``, :mod:`bench.pool.power`) sets it each step (:meth:`EscModel.set_supply`).
When a real ESC takes the place of an emulated one, :class:`RealEsc` reads its
``esc.Status`` to get the rotor speed that drives the plant and checks that it is the
ESC it should be.
"""
from __future__ import annotations

import collections
import math
import time
from typing import Callable, Mapping

from bench import errors, t200
from bench.canbus import codec, ids
from bench.canbus.clock import RateClock
from bench.devices.base import HEALTH_ERROR, HEALTH_OK, HEALTH_WARNING, Device, Outgoing

HEALTH_NAMES = {0: "OK", 1: "WARNING", 2: "ERROR", 3: "CRITICAL"}

#: Two instants closer than this (s) are the same: float sums like k h + dead_time miss a step by an ulp.
_TIME_TOL_S = 1e-9

_ESC_KEYS = ("n_max", "deadband", "reverse_gain", "tau", "dead_time", "timeout", "voltage", "current_max",
             "temperature")


class EscModel(Device):
    """ESC number ``index`` (esc_index 0-3 = thruster 1-4 of B(alpha), eq. 15) with its motor.

    ``params`` are the ``[esc]`` values (``params.load().values("esc")``); pass a
    changed copy to vary one, e.g. ``{**esc, "tau": 0.1}``.

    Rotor speed n (rpm) follows the steady speed n_ss of the command received
    ``dead_time`` s earlier through dn/dt = (n_ss - n)/tau, integrated exactly
    for piecewise-constant n_ss; n_ss = 0 when no command came for ``timeout`` s.

    Fault hooks: :meth:`force_rpm` (a dead or stuck rotor), :meth:`set_error_rate`
    (a rising ``error_count``).

    Supply: the T200 curve is the one at ``[esc].voltage``; :meth:`set_supply` gives another
    voltage and the factor s(V) it scales the steady speed by (n_ss = s(V) curve(u)), and the
    current becomes the same power at that voltage, I = current_max (|n|/n_max)^3 [esc].voltage / V.
    """

    accepts = frozenset({ids.DataTypeId.ESC_RAW_COMMAND})

    def __init__(self, index: int, params: Mapping[str, float], *, status_rate_hz: float = 20.0) -> None:
        if not 0 <= index < len(ids.ESC_NODES):
            raise ValueError(f"EscModel: index must be 0..{len(ids.ESC_NODES) - 1}, got {index}")
        missing = [key for key in _ESC_KEYS if key not in params]
        if missing:
            raise KeyError(f"EscModel: [esc] parameters missing: {', '.join(missing)}")
        super().__init__(ids.ESC_NODES[index])
        self.index = index
        self.params = dict(params)
        self.rpm = 0.0                       #: rotor speed now (rpm)
        self.error_count = 0
        self._pending: collections.deque[tuple[float, float]] = collections.deque()  # (effective at s, unity)
        self._unity = 0.0                    # command in effect (after the dead time)
        self._last_command_s = -math.inf     # when the last command was received
        self._status = RateClock(status_rate_hz)
        self._curve = t200.Curve(self.params)
        self._steady = (math.nan, 0.0)        # (unity, n_ss) of the last command looked up
        self._lag = (math.nan, 0.0)           # (dt, exp(-dt / tau)) of the last interval
        self._forced_rpm: float | None = None
        self._error_rate_per_s = 0.0
        self._errors_due = 0.0                # error_count not yet counted (fraction of one)
        self.supply_V = float(self.params["voltage"])   #: supply voltage now (V), reported in esc.Status
        self._speed_scale = 1.0               # s(V): the steady speed at a command over the curve's
        self._current_scale = 1.0             # [esc].voltage / V: the current of the same power

    # ------------------------------------------------------------------ fault hooks
    def force_rpm(self, rpm: float | None) -> None:
        """Fault: the rotor turns at ``rpm`` whatever it is told (0: dead); None: healthy again."""
        self._forced_rpm = rpm

    @property
    def forced_rpm(self) -> float | None:
        """The rotor speed a fault forces (rpm), None when healthy."""
        return self._forced_rpm

    @property
    def error_rate_per_s(self) -> float:
        return self._error_rate_per_s

    def set_error_rate(self, per_s: float) -> None:
        """Fault: ``error_count`` rises by ``per_s`` per second of simulated time (0: healthy)."""
        self._error_rate_per_s = per_s

    # ------------------------------------------------------------------ supply
    def set_supply(self, voltage_V: float, speed_scale: float) -> None:
        """The supply voltage from now on (V, > 0) and s(V), the steady rotor speed at a command over
        the curve's at ``[esc].voltage`` (1 there; the supply model knows how the T200 follows V)."""
        self.supply_V = voltage_V
        self._speed_scale = speed_scale
        self._current_scale = self.params["voltage"] / voltage_V

    def demand_rpm(self, t: float) -> float:
        """The steady speed the command in effect asks for at ``[esc].voltage`` (rpm): 0 after the
        command timeout, the forced speed while a fault forces one (what the supply model loads on)."""
        if self._forced_rpm is not None:
            return self._forced_rpm
        if t >= self._last_command_s + self.params["timeout"]:
            return 0.0
        return self._steady[1] if self._steady[0] == self._unity else self._steady_rpm(self._unity)

    # ------------------------------------------------------------------ inputs
    def command(self, raw: int, t: float) -> None:
        """An esc.RawCommand value for this ESC received at ``t`` (s); acts after the dead time."""
        self._pending.append((t + self.params["dead_time"], t200.unity_from_raw(raw)))
        self._last_command_s = t

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        if transfer.data_type_id != ids.DataTypeId.ESC_RAW_COMMAND:
            return False
        cmd = transfer.payload.cmd
        if len(cmd) <= self.index:  # as AP_Periph: a shorter array does not address this ESC
            return False
        self.command(cmd[self.index], t)
        return True

    # ------------------------------------------------------------------ physics
    def step(self, t: float, h: float) -> float:
        """Advance from ``t`` to ``t + h`` (s); the rotor speed at ``t + h`` (rpm)."""
        end, s = t + h, t
        pending = self._pending
        stop_at = self._last_command_s + self.params["timeout"]
        while True:
            while pending and pending[0][0] <= s + _TIME_TOL_S:     # t + dead_time lands on a step, give or take an ulp
                self._unity = pending.popleft()[1]
            if s >= end:
                break
            nxt = pending[0][0] if pending and pending[0][0] < end - _TIME_TOL_S else end
            if s < stop_at < nxt:
                nxt = stop_at
            target = 0.0 if s >= stop_at else self._steady_rpm(self._unity) * self._speed_scale
            self.rpm = target + (self.rpm - target) * self._decay(nxt - s)
            s = nxt
        if self._forced_rpm is not None:
            self.rpm = self._forced_rpm
        if self._error_rate_per_s:
            self._errors_due += self._error_rate_per_s * h
            whole = int(self._errors_due)
            self.error_count += whole
            self._errors_due -= whole
        return self.rpm

    def _steady_rpm(self, unity: float) -> float:
        """n_ss of a command (the T200 curve), remembered for the command in effect."""
        if self._steady[0] != unity:
            self._steady = (unity, self._curve.rpm(unity))
        return self._steady[1]

    def _decay(self, dt: float) -> float:
        """exp(-dt / tau) of the lag over ``dt`` s, remembered for the last interval (nearly always h)."""
        if self._lag[0] != dt:
            tau = self.params["tau"]
            self._lag = (dt, math.exp(-dt / tau) if tau > 0 else 0.0)
        return self._lag[1]

    def timed_out(self, t: float) -> bool:
        """True when no command came for ``timeout`` s (the motor is stopping or stopped)."""
        return t >= self._last_command_s + self.params["timeout"]

    # ------------------------------------------------------------------ outputs
    @property
    def current(self) -> float:
        """Supply current (A): current_max (|n|/n_max)^3 [esc].voltage / V."""
        return self.params["current_max"] * min(abs(self.rpm) / self.params["n_max"], 1.0) ** 3 * self._current_scale

    @property
    def telemetry(self) -> tuple[float, float, float, int]:
        """(voltage V, current A, temperature K, error_count), as its esc.Status reports them."""
        return self.supply_V, self.current, self.params["temperature"], self.error_count

    def status(self, t: float) -> codec.Record:
        """esc.Status now: rpm, supply voltage, current I = current_max (|n|/n_max)^3 [esc].voltage / V,
        temperature (K)."""
        load = min(abs(self.rpm) / self.params["n_max"], 1.0) ** 3
        return codec.message(
            ids.DataTypeId.ESC_STATUS,
            error_count=self.error_count,
            voltage=self.supply_V,
            current=self.params["current_max"] * load * self._current_scale,
            temperature=self.params["temperature"],
            rpm=int(round(self.rpm)),
            power_rating_pct=int(round(100 * load)),
            esc_index=self.index,
        )

    def outputs(self, t: float) -> list[Outgoing]:
        return [Outgoing(self.status(t), ids.PRIORITY_MEDIUM)] if self._status.due(t) else []

    def health(self) -> int:
        return HEALTH_WARNING if self.error_count else HEALTH_OK


class EscFault(errors.RunAborted):
    """A real ESC misbehaves: silent, or not configured as the bench expects (the run ends, exit 3)."""


def describe(index: int) -> str:
    """``ESC 2 (node 22)``: how messages name the ESC of esc_index ``index``."""
    return f"ESC {index + 1} (node {int(ids.ESC_NODES[index])})"


class RealEsc:
    """A real ESC on the bus in place of an emulated one: its rotor speed and telemetry, from its esc.Status.

    It must be node ``ids.ESC_NODES[index]`` and report ``esc_index = index``; an esc.Status
    of another esc_index from that node, or of this esc_index from another node, raises
    :class:`EscFault` (a wrong or duplicate index would drive the wrong thruster).  Its
    NodeStatus health is kept (:attr:`worst_health`); a health of ERROR or CRITICAL is an
    alert (:meth:`take_alerts`).  ``clock`` (wall-clock s) stamps each esc.Status, for
    :meth:`silent_since`.
    """

    accepts = frozenset({ids.DataTypeId.ESC_STATUS, ids.DataTypeId.NODE_STATUS})

    def __init__(self, index: int, clock: Callable[[], float] = time.monotonic) -> None:
        self.index = index
        self.node_id = ids.ESC_NODES[index]
        self.clock = clock
        self.rpm = 0.0                        #: last reported rotor speed (rpm)
        self.voltage = self.current = self.temperature = math.nan    #: last reported V, A, K
        self.error_count = 0
        self.updated_s = -math.inf            #: when it was reported (simulated s)
        self.updated_wall_s = -math.inf       #: when it was reported (wall clock s)
        self.health = HEALTH_OK               #: last NodeStatus health
        self.worst_health = HEALTH_OK
        self._alerts: list[str] = []

    @property
    def name(self) -> str:
        return describe(self.index)

    def handle(self, transfer: codec.Transfer, t: float) -> bool:
        source = transfer.source_node_id
        if transfer.data_type_id == ids.DataTypeId.NODE_STATUS:
            if source != self.node_id or transfer.request is not None:
                return False
            self._health(int(transfer.payload.health), t)
            return True
        index = int(transfer.payload.esc_index)
        if source == self.node_id and index != self.index:
            raise EscFault(f"{self.name} reports esc_index {index}, expected {self.index} "
                           f"(esc_index = thruster number - 1) at t = {t:.2f} s")
        if index != self.index:
            return False
        if source != self.node_id:
            raise EscFault(f"node {source} reports esc_index {index}, the index of {self.name}: a duplicate "
                           f"esc_index (each ESC must be node 20 + its thruster number) at t = {t:.2f} s")
        p = transfer.payload
        self.rpm = float(p.rpm)
        self.voltage, self.current, self.temperature = float(p.voltage), float(p.current), float(p.temperature)
        self.error_count = int(p.error_count)
        self.updated_s, self.updated_wall_s = t, self.clock()
        return True

    def _health(self, health: int, t: float) -> None:
        if health >= HEALTH_ERROR and self.health < HEALTH_ERROR:
            self._alerts.append(f"{self.name} reports health {HEALTH_NAMES.get(health, health)} at t = {t:.2f} s")
        self.health = health
        self.worst_health = max(self.worst_health, health)

    def take_alerts(self) -> list[str]:
        """What went wrong since the last call (health ERROR or CRITICAL), one line each."""
        alerts, self._alerts = self._alerts, []
        return alerts

    def silent_since(self, timeout_s: float) -> float | None:
        """The simulated time of the last esc.Status when none came for ``timeout_s`` s of wall clock, else None."""
        return self.updated_s if self.clock() - self.updated_wall_s > timeout_s else None

    @property
    def heard(self) -> bool:
        """True once an esc.Status came."""
        return self.updated_wall_s > -math.inf

    @property
    def telemetry(self) -> tuple[float, float, float, int]:
        """(voltage V, current A, temperature K, error_count) of the last esc.Status."""
        return self.voltage, self.current, self.temperature, self.error_count

    def step(self, t: float, h: float) -> float:
        """The rotor speed to apply over [t, t + h] (rpm): the last one reported (the master
        ends the run before it is older than ``[run].esc_timeout_s``)."""
        return self.rpm
