"""T200 curve and the emulated ESC: dead band, asymmetry, dead time, exact lag, timeout, esc.Status."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench import params, t200
from bench.canbus import codec, ids
from bench.canbus.ids import DataTypeId
from bench.devices.esc import EscModel

ESC = params.load().values("esc")
FULL = ids.RAW_COMMAND_FULL_SCALE


# ---------------------------------------------------------------------- curve
def test_curve_dead_band_and_asymmetric_full_scale():
    db = ESC["deadband"]
    assert t200.rpm_from_command(0.0, ESC) == 0.0
    assert t200.rpm_from_command(0.99 * db, ESC) == 0.0
    assert t200.rpm_from_command(-0.99 * db, ESC) == 0.0
    assert t200.rpm_from_command(1.0, ESC) == pytest.approx(ESC["n_max"])
    assert t200.rpm_from_command(-1.0, ESC) == pytest.approx(-ESC["reverse_gain"] * ESC["n_max"])
    assert t200.rpm_from_command(2.0, ESC) == t200.rpm_from_command(1.0, ESC)       # clipped
    assert 3400 < t200.rpm_from_command(1.0, ESC) < 3600                             # about 3533 rpm at 16 V
    u = np.linspace(-1, 1, 401)
    rpm = t200.rpm_from_command(u, ESC)
    assert np.all(np.diff(rpm) >= 0)                                                 # monotonic
    assert t200.rpm_from_command(0.5, ESC) > -t200.rpm_from_command(-0.5, ESC)       # reverse weaker


def test_inverse_curve_round_trips():
    rpm = np.concatenate([np.linspace(-ESC["reverse_gain"] * ESC["n_max"], -1, 50), [0.0],
                          np.linspace(1, ESC["n_max"], 50)])
    unity = t200.command_from_rpm(rpm, ESC)
    assert np.allclose(t200.rpm_from_command(unity, ESC), rpm)
    assert t200.command_from_rpm(0.0, ESC) == 0.0
    assert t200.command_from_rpm(1.0, ESC) == pytest.approx(ESC["deadband"], abs=1e-3)
    assert t200.command_from_rpm(1e6, ESC) == 1.0 and t200.command_from_rpm(-1e6, ESC) == -1.0


def test_raw_command_scaling_is_reversible():
    assert t200.raw_from_unity(1.0) == FULL and t200.raw_from_unity(-1.0) == -FULL
    assert t200.raw_from_unity(5.0) == FULL
    assert t200.unity_from_raw(FULL) == 1.0 and t200.unity_from_raw(-FULL) == -1.0
    raw = np.arange(-FULL, FULL + 1, 97)
    assert np.array_equal(t200.raw_from_unity(t200.unity_from_raw(raw)), raw)


def test_curve_needs_its_parameters():
    with pytest.raises(KeyError, match="'deadband' missing"):
        t200.rpm_from_command(0.5, {"n_max": 3533.0, "reverse_gain": 0.9})
    with pytest.raises(ValueError, match="deadband < 1"):
        t200.rpm_from_command(0.5, {**ESC, "deadband": 1.5})


# ---------------------------------------------------------------------- dynamics
def run(esc: EscModel, duration: float, h: float = 0.01, command=None, t0: float = 0.0) -> list[float]:
    """Steps of h from t0 for duration; ``command(t)`` gives a raw value to send at the start of a step (or None)."""
    out = []
    for k in range(int(round(duration / h))):
        t = t0 + k * h
        if command is not None and (raw := command(t)) is not None:
            esc.command(raw, t)
        out.append(esc.step(t, h))
    return out


def test_step_response_is_dead_time_then_exact_first_order_lag():
    esc = EscModel(0, ESC)
    esc.command(FULL, 0.0)
    rpm = run(esc, 0.3)
    n_ss, tau, dead = ESC["n_max"], ESC["tau"], ESC["dead_time"]
    for k, value in enumerate(rpm):
        t = (k + 1) * 0.01
        expected = 0.0 if t <= dead else n_ss * (1 - math.exp(-(t - dead) / tau))
        assert value == pytest.approx(expected, abs=1e-9), t


@pytest.mark.parametrize("h", [0.001, 0.0037, 0.05, 0.4])
def test_discretisation_is_exact_whatever_the_step(h):
    reference = EscModel(1, ESC)
    reference.command(-FULL // 2, 0.0)
    reference.step(0.0, 0.4)
    esc = EscModel(1, ESC)
    esc.command(-FULL // 2, 0.0)
    t = 0.0
    while t < 0.4 - 1e-12:
        dt = min(h, 0.4 - t)
        esc.step(t, dt)
        t += dt
    assert esc.rpm == pytest.approx(reference.rpm, rel=1e-12)
    assert esc.rpm < 0


def test_tau_is_configurable():
    slow, fast = EscModel(0, {**ESC, "tau": 0.2}), EscModel(0, {**ESC, "tau": 0.02})
    for esc in (slow, fast):
        esc.command(FULL, 0.0)
        esc.step(0.0, 0.1)
    assert fast.rpm > slow.rpm > 0
    assert slow.rpm == pytest.approx(ESC["n_max"] * (1 - math.exp(-(0.1 - ESC["dead_time"]) / 0.2)))


def test_command_timeout_stops_the_motor():
    esc = EscModel(2, ESC)
    rpm = run(esc, 1.5, command=lambda t: FULL if t < 0.3 else None)   # commands stop at 0.3 s
    last_command, timeout, tau = 0.29, ESC["timeout"], ESC["tau"]
    stop = last_command + timeout
    k_stop = int(round(stop / 0.01))
    assert rpm[k_stop - 1] > 0.99 * ESC["n_max"]                         # still running until the timeout
    assert rpm[k_stop + 9] == pytest.approx(rpm[k_stop - 1] * math.exp(-0.1 / tau), rel=1e-9)
    assert rpm[-1] < 0.01 * ESC["n_max"] and esc.timed_out(1.5)
    kept = EscModel(2, ESC)
    assert run(kept, 1.5, command=lambda t: FULL)[-1] == pytest.approx(ESC["n_max"])  # commands keep it alive


def test_reverse_command_and_zero_in_dead_band():
    esc = EscModel(3, ESC)
    run(esc, 1.0, command=lambda t: -FULL)
    assert esc.rpm == pytest.approx(-ESC["reverse_gain"] * ESC["n_max"])
    run(esc, 1.0, command=lambda t: int(0.5 * ESC["deadband"] * FULL), t0=1.0)
    n_reverse = -ESC["reverse_gain"] * ESC["n_max"]
    assert esc.rpm == pytest.approx(n_reverse * math.exp(-(1.0 - ESC["dead_time"]) / ESC["tau"]), rel=1e-6)


def test_handles_raw_command_by_index_only():
    esc = EscModel(2, ESC)
    raw = codec.Transfer(DataTypeId.ESC_RAW_COMMAND, ids.NodeId.CONTROLLER, 0, 8,
                         codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[0, 0, FULL, 0]))
    short = codec.Transfer(DataTypeId.ESC_RAW_COMMAND, ids.NodeId.CONTROLLER, 1, 8,
                           codec.message(DataTypeId.ESC_RAW_COMMAND, cmd=[FULL, FULL]))
    other = codec.Transfer(DataTypeId.NODE_STATUS, ids.NodeId.CONTROLLER, 0, 24, codec.message(DataTypeId.NODE_STATUS))
    assert not esc.handle(short, 0.0) and not esc.handle(other, 0.0)
    assert esc.step(0.0, 0.2) == 0.0
    assert esc.handle(raw, 0.2)
    assert esc.step(0.2, 0.5) > 0.9 * ESC["n_max"]
    assert esc.node_id == ids.ESC_NODES[2]
    with pytest.raises(ValueError, match="index must be 0..3"):
        EscModel(4, ESC)
    with pytest.raises(KeyError, match="tau"):
        EscModel(0, {k: v for k, v in ESC.items() if k != "tau"})


# ---------------------------------------------------------------------- status
def test_status_reports_t200_data():
    esc = EscModel(1, ESC)
    run(esc, 1.0, command=lambda t: FULL)
    status = esc.status(1.0)
    assert status.esc_index == 1 and status.rpm == round(esc.rpm)
    assert status.voltage == pytest.approx(ESC["voltage"])
    assert status.current == pytest.approx(ESC["current_max"], rel=1e-3)
    assert status.power_rating_pct == 100
    assert status.temperature == pytest.approx(ESC["temperature"], abs=0.2)    # float16 in the message
    half = EscModel(0, ESC)
    half.rpm = ESC["n_max"] / 2
    assert half.status(0.0).current == pytest.approx(ESC["current_max"] / 8, rel=1e-3)


def test_status_rate_and_node_status_on_simulated_time():
    esc = EscModel(0, ESC, status_rate_hz=20.0)
    kinds = []
    for k in range(100):                                                     # 1 s of 10 ms steps
        esc.step(k * 0.01, 0.01)
        kinds += [codec.get_dronecan_data_type(m.payload).default_dtid for m in esc.messages((k + 1) * 0.01)]
    assert kinds.count(DataTypeId.ESC_STATUS) == 20                         # >= 10 Hz
    assert kinds.count(DataTypeId.NODE_STATUS) == 1
