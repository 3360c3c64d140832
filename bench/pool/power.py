"""``[pool.power]``: the supply of the four ESCs through the power line, and the T200 at that voltage.

T200 at a voltage V (Blue Robotics T200 data: 3.71 kgf of forward thrust at full command at
12 V, 5.25 kgf at 16 V): thrust goes as n^2 (``K_f n |n|``), so the rotor speed at a command
goes as s(V) = (V / V_0)^beta, V_0 = [esc].voltage (16 V, where the curve of bench/t200.py
is), with beta = ln(3.71 / 5.25) / (2 ln(12 / 16)) = 0.6034 (speed proportional to voltage,
beta = 1, would give 2.95 kgf at 12 V).  The electrical power at a speed is the propeller's,
P = V_0 I_max (|n| / n_max)^3 ([esc].current_max at n_max), so at voltage V an ESC draws P / V.

Supply: open-circuit voltage falling linearly with the charge used (by ``drop_V`` from
``full_V`` over ``capacity_Ah``), a series resistance R (the source's and the line's), a
current limit I_lim.  The ESCs' steady demand at V_0, sum I_max (|n_cmd,i| / n_max)^3 (the
speed each command in effect asks for at V_0), followed with the rotors' lag ([esc].tau: a
first-order filter, exact for piecewise-constant commands), is I_0; it draws
I(V) = I_0 (V / V_0)^(3 beta - 1) at V, so the terminal voltage solves (quasi-static)

    V = V_oc(q) - R I(V),   and  V = V_0 (I_lim / I_0)^(1 / (3 beta - 1))  where I(V) > I_lim

(a current-limited source sags to the voltage that gives its limit).  Each step, before
the ESCs step: q grows by the current the ESCs drew over the last step, V is solved, and
every emulated ESC gets V and s(V) (:meth:`bench.devices.esc.EscModel.set_supply`).  Real
ESCs (``--real-esc``) have their own supply and are left alone.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

from ..devices.esc import EscModel
from ..scenario.pool.water import Power


def speed_scale(voltage_V: float, nominal_V: float, exponent: float) -> float:
    """s(V) = (V / V_0)^beta: the steady rotor speed at a command over the one at V_0."""
    return (voltage_V / nominal_V) ** exponent


class Supply:
    """The supply of one run: :meth:`apply` each step before the ESCs step; ``voltage_V`` the terminal voltage."""

    name = "power"

    def __init__(self, spec: Power, esc: Mapping[str, float], rotors: Sequence = ()):
        self.spec = spec
        self.nominal_V, self.n_max, self.current_max_A = esc["voltage"], esc["n_max"], esc["current_max"]
        self.beta = spec.speed_exponent
        self.e = 3.0 * spec.speed_exponent - 1.0            # I(V) ~ V^e at a command (> 0: beta > 1/3)
        self.escs = [r for r in rotors if isinstance(r, EscModel)]
        self.lag = 0.0                                       # exp(-h / tau), set on the first step
        self._lag_h = None
        self.demand_lagged_A = 0.0                           # I_0 (A at V_0)
        self.tau_s = esc["tau"]
        self.charge_Ah = 0.0
        self.voltage_V = spec.full_V
        self.limited = False
        self.min_V, self.limited_s, self.max_current_A = spec.full_V, 0.0, 0.0
        scale = speed_scale(spec.full_V, self.nominal_V, self.beta)
        for esc in self.escs:                                 # from the start: the supply's voltage
            esc.set_supply(spec.full_V, scale)

    def open_circuit_V(self) -> float:
        """V_oc(q): linear from full_V down by drop_V over the capacity, then full_V - drop_V."""
        s = self.spec
        used = self.charge_Ah / s.capacity_Ah
        return max(s.full_V - s.drop_V * (used if used < 1.0 else 1.0), 1e-3)

    def terminal_V(self, demand_A: float, guess_V: float | None = None) -> tuple[float, bool]:
        """(V, limited) for a steady demand I_0 (A at V_0): V = V_oc - R I(V), or the current limit's V.

        Newton on g(V) = V + R I_0 (V / V_0)^e - V_oc (increasing in V: one root below V_oc), from
        ``guess_V`` (the last step's voltage: one iteration, mostly) or V_oc, to about 1 nV."""
        v_oc = self.open_circuit_V()
        if demand_A <= 0.0:
            return v_oc, False
        v0, e, r = self.nominal_V, self.e, self.spec.resistance_ohm
        v = v_oc
        if r > 0.0:
            if guess_V is not None and 0.0 < guess_V < v_oc:
                v = guess_V
            for _ in range(8):
                x = (v / v0) ** e
                step = (v + r * demand_A * x - v_oc) / (1.0 + r * demand_A * e * x / v)
                v = max(v - step, 1e-3 * v_oc)
                if -1e-5 < step < 1e-5:                      # quadratic: the next step would be < 1e-9 V
                    break
        if demand_A * (v / v0) ** e > self.spec.current_limit_A:
            return v0 * (self.spec.current_limit_A / demand_A) ** (1.0 / e), True
        return v, False

    def apply(self, t: float, h: float) -> None:
        """Before the ESCs step over [t, t + h]: count the charge of the last step, set V and s(V)."""
        drawn, demand, n_max = 0.0, 0.0, self.n_max
        for esc in self.escs:
            drawn += esc.current
            f = abs(esc.demand_rpm(t)) / n_max
            demand += f * f * f
        self.charge_Ah += drawn * h / 3600.0
        if drawn > self.max_current_A:
            self.max_current_A = drawn
        if h != self._lag_h:
            self._lag_h, self.lag = h, (math.exp(-h / self.tau_s) if self.tau_s > 0 else 0.0)
        demand *= self.current_max_A                       # the commands' steady demand at V_0 (A)
        self.demand_lagged_A = demand + (self.demand_lagged_A - demand) * self.lag
        v, self.limited = self.terminal_V(self.demand_lagged_A, None if self.limited else self.voltage_V)
        if v != self.voltage_V:
            self.voltage_V = v
            scale = speed_scale(v, self.nominal_V, self.beta)
            for esc in self.escs:
                esc.set_supply(v, scale)
            if v < self.min_V:
                self.min_V = v
        if self.limited:
            self.limited_s += h

    def counters(self) -> dict[str, float]:
        """What summary.json records of the supply: its lowest voltage, the charge used, the time at its limit."""
        return {"supply_min_V": round(self.min_V, 4), "charge_used_Ah": round(self.charge_Ah, 6),
                "current_limited_s": round(self.limited_s, 3), "supply_max_current_A": round(self.max_current_A, 3)}
