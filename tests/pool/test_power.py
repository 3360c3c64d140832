"""[pool.power]: the T200 at another voltage against its data, the supply's sag, limit and discharge,
and the emulated ESCs reporting the voltage they get."""
from __future__ import annotations

import pytest

from bench.canbus import ids
from bench.devices.esc import EscModel
from bench.pool import Environment
from bench.pool.power import Supply, speed_scale
from bench.scenario.pool.water import Power
from support.pool import ESC, PLANT, scenario

H = 0.01
FULL = ids.RAW_COMMAND_FULL_SCALE
KGF_12V, KGF_16V = 3.71, 5.25          # Blue Robotics T200: maximum forward thrust at 12 V and 16 V


def escs(n: int = 4) -> list[EscModel]:
    return [EscModel(i, ESC) for i in range(n)]


def spin(supply: Supply, rotors: list[EscModel], raw: int, seconds: float = 2.0) -> None:
    """Every ESC at the command ``raw`` until the rotors settle, the supply set before each step."""
    for k in range(round(seconds / H)):
        t = k * H
        for esc in rotors:
            esc.command(raw, t)
        supply.apply(t, H)
        for esc in rotors:
            esc.step(t, H)


def thrust_N(rpm: float) -> float:
    return PLANT["K_f"] * rpm * abs(rpm)


def test_full_command_thrust_at_12_V_over_16_V_is_the_t200_data_s():
    """5.25 kgf at 16 V is the curve itself (K_f n_max^2 = 51 N); 12 V gives 3.71/5.25 of it."""
    thrust = {}
    for volts in (12.0, 16.0):
        rotors = escs(1)
        spin(Supply(Power(source="assumed", full_V=volts, resistance_ohm=0.0, current_limit_A=1e6), ESC, rotors),
             rotors, FULL)
        thrust[volts] = thrust_N(rotors[0].rpm)
        assert rotors[0].status(0.0).voltage == pytest.approx(volts, rel=1e-3)     # esc.Status says it
    assert thrust[16.0] == pytest.approx(KGF_16V * 9.80665, rel=0.02)              # the curve's own point
    assert thrust[12.0] / thrust[16.0] == pytest.approx(KGF_12V / KGF_16V, rel=0.005)
    assert (12.0 / 16.0) ** 2 < thrust[12.0] / thrust[16.0]       # more than speed proportional to V gives


def test_the_current_is_the_same_power_at_the_lower_voltage():
    rotors = escs(1)
    supply = Supply(Power(source="assumed", full_V=12.0, resistance_ohm=0.0, current_limit_A=1e6), ESC, rotors)
    spin(supply, rotors, FULL)
    v = supply.voltage_V                                         # 12 V less the little charge of 2 s used
    assert v == pytest.approx(12.0, abs=0.01)
    s = speed_scale(v, 16.0, Power(source="assumed").speed_exponent)
    expected = ESC["current_max"] * s ** 3 * 16.0 / v                               # P(n) / V
    assert rotors[0].current == pytest.approx(expected, rel=1e-4)        # the rotor lags V as it falls
    assert rotors[0].telemetry[:2] == (v, rotors[0].current)


def test_the_supply_sags_by_its_resistance_times_the_current_drawn():
    rotors = escs()
    supply = Supply(Power(source="assumed", full_V=16.0, resistance_ohm=0.2, current_limit_A=1e6), ESC, rotors)
    spin(supply, rotors, int(0.6 * FULL))
    drawn = sum(esc.current for esc in rotors)
    assert drawn > 10.0                                                              # A
    assert supply.voltage_V == pytest.approx(supply.open_circuit_V() - 0.2 * drawn, rel=1e-5)   # V = V_oc - R I
    assert not supply.limited and all(esc.supply_V == supply.voltage_V for esc in rotors)


def test_at_its_current_limit_the_supply_sags_to_the_voltage_that_gives_the_limit():
    rotors, free = escs(), escs()
    limited = Supply(Power(source="assumed", resistance_ohm=0.0, current_limit_A=20.0), ESC, rotors)
    spin(limited, rotors, FULL)
    spin(Supply(Power(source="assumed", resistance_ohm=0.0, current_limit_A=1e6), ESC, free), free, FULL)
    assert sum(esc.current for esc in rotors) == pytest.approx(20.0, rel=1e-3)
    assert sum(esc.current for esc in free) == pytest.approx(4 * ESC["current_max"], rel=1e-3)
    assert limited.limited and limited.limited_s > 0 and limited.voltage_V < 12.0
    assert thrust_N(rotors[0].rpm) < 0.6 * thrust_N(free[0].rpm)                  # not enough power


def test_the_open_circuit_voltage_falls_with_the_charge_used():
    rotors = escs()
    supply = Supply(Power(source="assumed", full_V=16.0, drop_V=3.0, capacity_Ah=0.02, resistance_ohm=0.0,
                          current_limit_A=1e6), ESC, rotors)
    spin(supply, rotors, int(0.5 * FULL), seconds=3.0)
    assert supply.charge_Ah > 0.001
    assert supply.open_circuit_V() == pytest.approx(16.0 - 3.0 * supply.charge_Ah / 0.02, rel=1e-12)
    assert supply.voltage_V < 16.0 - 0.1
    spin(supply, rotors, int(0.5 * FULL), seconds=30.0)                            # past the capacity
    assert supply.open_circuit_V() == 13.0


def test_in_the_environment_only_emulated_escs_get_the_supply_and_off_it_is_the_nominal_voltage():
    class RealEsc:                                   # a stand-in: anything but an EscModel is real hardware
        current = 5.0

    rotors = [*escs(3), RealEsc()]
    env = Environment(scenario(pool={"power": {"resistance_ohm": 0.5}}), PLANT, ESC)
    env.attach(rotors)
    assert env.power is not None and len(env.power.escs) == 3
    for esc in rotors[:3]:
        esc.command(FULL, 0.0)
    for k in range(5):                               # past the ESCs' dead time
        env.supply(k * H, H)
        for esc in rotors[:3]:
            esc.step(k * H, H)
    assert env.telemetry[-1] == env.power.voltage_V < 16.0
    off = Environment(scenario(pool={"power": {"enabled": False}}), PLANT, ESC)
    off.attach(escs())
    off.supply(0.0, H)
    assert off.power is None and off.telemetry[-1] == ESC["voltage"]


def test_the_sag_follows_the_rotors_spin_up_not_the_command():
    """A step of command: the supply sags as the rotors spin up (their lag tau), not at once."""
    rotors = escs()
    supply = Supply(Power(source="assumed", resistance_ohm=0.2, current_limit_A=1e6), ESC, rotors)
    sag = []
    for k in range(100):
        t = k * H
        for esc in rotors:
            esc.command(int(0.6 * FULL), t)
        supply.apply(t, H)
        sag.append(supply.open_circuit_V() - supply.voltage_V)
        for esc in rotors:
            esc.step(t, H)
    start = round(ESC["dead_time"] / H)                       # the first step the command is in effect
    final = sag[-1]
    assert sag[start - 1] == 0.0 and 0.0 < sag[start] < 0.2 * final
    assert sag[start + round(5 * ESC["tau"] / H)] == pytest.approx(final, rel=0.02)


def test_the_escs_get_the_supply_s_voltage_from_the_start():
    rotors = escs(2)
    Supply(Power(source="assumed", full_V=12.5), ESC, rotors)
    assert [esc.supply_V for esc in rotors] == [12.5, 12.5]
    assert rotors[0].status(0.0).voltage == pytest.approx(12.5, abs=0.01)
