"""The bus-free controller core: modes, failsafe on sensor silence, ESC health, timing."""
import logging
import math

import numpy as np
import pytest

from bench import params
from bench.controller.config import default_config
from bench.controller.core import Command, Controller, Health, Mode, Setpoint
from bench.canbus.clock import RateClock
from bench.controller.schedule import OnChange

PLANT = params.load().values("plant")
LEVEL = (0.0, 0.0, 0.0, 1.0)
AT_REST = (0.0, 0.0, -PLANT["g"])


def pressure_at(depth_m):
    # level: the sensor port is sensor_z above/below the body origin
    return PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * (depth_m + PLANT["sensor_z"])


def setpoint(t, depth=1.0, armed=True, gripper=False, yaw=0.0):
    return Setpoint(t, depth, 0.0, 0.0, yaw, gripper_close=gripper, armed=armed)


def sample(controller, t, depth=0.8):
    controller.on_pressure(pressure_at(depth))
    return controller.on_ahrs(t, LEVEL, (0.0, 0.0, 0.0), AT_REST)


def fresh_escs(controller, t):
    for node, index in zip((21, 22, 23, 24), range(4)):
        controller.on_node_status(node, 0)
        controller.on_esc_status(index, 0)


@pytest.fixture
def controller():
    return Controller(default_config())


def test_one_command_per_ahrs_sample_and_thrust_when_armed(controller):
    assert controller.on_setpoint(setpoint(0.0)) is None
    command = sample(controller, 0.0)
    assert isinstance(command, Command) and command.mode == Mode.ACTIVE
    # 0.2 m above the 1.0 m reference: push down, all four thrusters alike (pure heave)
    assert command.wrench[0] > 0 and len(command.raw) == 4
    assert len(set(command.raw)) == 1 and command.raw[0] > 0
    np.testing.assert_allclose(controller.allocator.rows @ command.thrust, command.wrench, atol=1e-9)


def test_disarmed_and_no_setpoint_give_zero_thrust(controller):
    command = sample(controller, 0.0)
    assert command.mode == Mode.DISARMED and command.raw == (0, 0, 0, 0)
    controller.on_setpoint(setpoint(0.01, armed=False))
    command = sample(controller, 0.01)
    assert command.mode == Mode.DISARMED and command.raw == (0, 0, 0, 0)
    controller.on_setpoint(setpoint(0.02, armed=True))
    assert sample(controller, 0.02).mode == Mode.ACTIVE


def test_ahrs_silence_goes_to_failsafe_and_back(controller):
    t = 0.0
    for _ in range(50):
        controller.on_setpoint(setpoint(t))
        fresh_escs(controller, t)
        assert sample(controller, t).mode == Mode.ACTIVE
        t = round(t + 0.01, 6)
    assert controller.health == Health.OK
    last_ahrs = t - 0.01
    # the AHRS stops; setpoints keep coming with their timestamps
    replies = []
    while t <= last_ahrs + 0.8:
        replies.append((t, controller.on_setpoint(setpoint(t))))
        t = round(t + 0.01, 6)
    before = [r for s, r in replies if s - last_ahrs <= 0.5]
    after = [r for s, r in replies if s - last_ahrs > 0.5 + 1e-9]
    assert all(r is None for r in before)                          # within 0.5 s: nothing sent
    assert after and all(r is not None and r.raw == (0, 0, 0, 0) and r.mode == Mode.FAILSAFE for r in after)
    assert controller.health == Health.ERROR and controller.stale_sensors() == ["ahrs", "depth"]
    # the AHRS comes back: active again, filters restarted
    command = sample(controller, t)
    assert command.mode == Mode.ACTIVE and controller.health == Health.OK
    assert command.raw != (0, 0, 0, 0)


def test_depth_sensor_silence_also_fails_safe(controller):
    controller.on_setpoint(setpoint(0.0))
    assert sample(controller, 0.0).mode == Mode.ACTIVE
    t = 0.0
    for k in range(1, 80):                 # AHRS only from now on
        t = k * 0.01
        command = controller.on_ahrs(t, LEVEL, (0, 0, 0), AT_REST)
        assert command.mode == (Mode.FAILSAFE if t > 0.5 + 1e-9 else Mode.ACTIVE)
    assert command.raw == (0, 0, 0, 0) and controller.health == Health.ERROR
    assert controller.stale_sensors() == ["depth"]


def test_no_depth_yet_means_no_thrust_but_no_error(controller):
    controller.on_setpoint(setpoint(0.0))
    command = controller.on_ahrs(0.0, LEVEL, (0, 0, 0), AT_REST)
    assert command.mode == Mode.FAILSAFE and command.raw == (0, 0, 0, 0)
    assert controller.health == Health.OK                     # a startup, not a silence
    assert sample(controller, 0.01).mode == Mode.ACTIVE


def test_esc_errors_and_offline_give_warning(controller, caplog):
    caplog.set_level(logging.INFO, logger="bench.controller")
    controller.on_setpoint(setpoint(0.0))
    t = 0.0
    for k in range(100):
        t = k * 0.01
        fresh_escs(controller, t)
        sample(controller, t)
    assert controller.health == Health.OK
    controller.on_esc_status(2, 5)                          # ESC 3 counts errors
    sample(controller, t + 0.01)
    assert controller.health == Health.WARNING and 2 in controller.esc_problems
    assert "ESC 3 (node 23) reports errors" in caplog.text
    # errors stop: the warning clears after the hold time; then ESC 1 falls silent
    t0 = t + 0.01
    for k in range(1, 500):
        t = t0 + k * 0.01
        for node, index in zip((22, 23, 24), (1, 2, 3)):
            controller.on_node_status(node, 0)
            controller.on_esc_status(index, 5)
        sample(controller, t)
        if k == 350:
            assert 2 not in controller.esc_problems
    assert controller.esc_problems == {0: "offline (no NodeStatus or esc.Status for 3 s)"}
    assert controller.health == Health.WARNING
    assert "ESC 1 (node 21) offline" in caplog.text and "ESC 3 (node 23) back to normal" in caplog.text


def test_esc_node_health_counts(controller):
    controller.on_setpoint(setpoint(0.0))
    sample(controller, 0.0)
    fresh_escs(controller, 0.0)
    controller.on_node_status(24, 1)
    sample(controller, 0.01)
    assert controller.esc_problems == {3: "NodeStatus health 1"} and controller.health == Health.WARNING


def test_same_messages_same_commands():
    """Deterministic: the commands depend only on the messages and their timestamps."""
    def run():
        c = Controller(default_config())
        out = []
        for k in range(200):
            t = k * 0.01
            c.on_setpoint(setpoint(t, depth=1.0 + 0.3 * (k > 50), yaw=0.2 * (k > 100)))
            c.on_pressure(pressure_at(0.8 + 0.001 * k))
            out.append(c.on_ahrs(t, (0.01, -0.02, 0.05 * math.sin(k / 30), 1.0), (0.01, 0.0, -0.02),
                                 (0.1, 0, -9.7)).raw)
        return out
    assert run() == run()


def test_timestamps_not_wall_clock_drive_the_filters():
    """The same sample sequence stamped at 100 Hz and at 50 Hz gives different derivatives
    (the filters use dt), and equal stamps give equal results whatever the call timing."""
    def last_accel(dt):
        c = Controller(default_config())
        c.on_setpoint(setpoint(0.0))
        for k in range(20):
            c.on_pressure(pressure_at(0.8))
            c.on_ahrs(k * dt, LEVEL, (0.01 * k, 0, 0), AT_REST)
        return c.estimator._euler_accel[0].y
    assert last_accel(0.01) == pytest.approx(2 * last_accel(0.02), rel=0.2)


def test_nan_timestamp_is_rejected(controller):
    with pytest.raises(ValueError, match="timestamp"):
        controller.on_ahrs(math.nan, LEVEL, (0, 0, 0), AT_REST)


def test_periodic_and_on_change():
    p = RateClock.every(0.1)
    due = [k for k in range(100) if p.due(k * 0.01)]
    assert due == list(range(0, 100, 10))
    g = OnChange(repeat_s=1.0)
    sends = [k for k in range(300) if g.due(k * 0.01, k >= 150)]
    assert sends == [0, 100, 150, 250]
    assert not OnChange().due(0.0, None)


def test_unusable_messages_are_ignored_not_fatal(controller, caplog):
    caplog.set_level(logging.WARNING, logger="bench.controller")
    controller.on_setpoint(setpoint(0.0))
    good = sample(controller, 0.0)
    # a NaN reference keeps the previous setpoint
    controller.on_setpoint(Setpoint(0.01, math.nan, 0, 0, 0, gripper_close=False, armed=True))
    assert controller.setpoint.depth_m == 1.0
    # a NaN pressure is dropped; a NaN gyro sample is held (last command), then counts as silence
    controller.on_pressure(math.nan)
    held = controller.on_ahrs(0.01, LEVEL, (math.nan, 0, 0), AT_REST)
    assert held.raw == good.raw and held.time_s == 0.01
    t = 0.01
    while t < 0.6:
        t += 0.01
        command = controller.on_ahrs(t, (0, 0, 0, 0), (0, 0, 0), AT_REST)
    assert command.mode == Mode.FAILSAFE and command.raw == (0, 0, 0, 0) and controller.health == Health.ERROR
    assert controller.rejected["ahrs.Solution"] > 50 and controller.rejected["air_data.StaticPressure"] == 1
    assert "udrobot.PilotSetpoint (1 so far)" in caplog.text


def test_ahrs_silence_with_the_depth_sensor_still_talking(controller):
    controller.on_setpoint(setpoint(0.0))
    sample(controller, 0.0)
    t = 0.0
    while t < 0.7:
        t = round(t + 0.01, 6)
        controller.on_setpoint(setpoint(t))
        controller.on_pressure(pressure_at(0.8))        # no timestamp: received at the latest known time
    assert controller.stale_sensors() == ["ahrs"]
