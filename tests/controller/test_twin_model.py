"""Closed loop on the 6-DOF NumPy twin with the bench's emulated ESCs and noisy sensors.

No bus: the messages' contents go straight into the controller core, as the bench
would deliver them every 10 ms.  This is the reference plant of the bench (the
equations of the FMU), with everything the decoupled design leaves out: coupling
through C(nu), quadratic drag, the ESC dead time and lag, sensor noise.
"""
import numpy as np
import pytest

from bench import params
from bench.canbus.attitude import quaternion_xyzw_from_euler
from bench.controller.config import default_config
from bench.controller.core import Controller, Setpoint
from bench.controller.gains import step_overshoot

twin_module = pytest.importorskip("bench.twin")
esc_module = pytest.importorskip("bench.devices.esc")
sensors_module = pytest.importorskip("bench.devices.sensors")
from bench.fmu.variables import INDEX  # noqa: E402  (with the twin)

from support.closed_loop import step_metrics, theory_settling  # noqa: E402

DT = 0.01


def run_depth_step(config, seed, duration=14.0):
    robot = params.load()
    twin = twin_module.Twin(start={"z": 0.5})
    rng = np.random.default_rng(seed)
    imu = sensors_module.ImuAhrsModel(robot.values("sensors"), rng, 1 / DT)
    depth = sensors_module.DepthSensorModel(robot.values("sensors"), rng, 1 / DT)
    escs = [esc_module.EscModel(i, robot.values("esc")) for i in range(4)]
    controller = Controller(config)
    t_log, z_log = [], []
    for k in range(round(duration / DT)):
        t = k * DT
        out = twin.outputs()
        imu.set_truth(twin.state[3:6], twin.state[9:12], out[[INDEX["f_x"], INDEX["f_y"], INDEX["f_z"]]])
        depth.set_truth(out[INDEX["pressure"]])
        controller.on_setpoint(Setpoint(t, 0.5 + 0.5 * (t >= 1.0), 0.0, 0.0, 0.0, gripper_close=False, armed=True))
        controller.on_pressure(depth.reading())
        s = imu.sample()
        command = controller.on_ahrs(t, quaternion_xyzw_from_euler(*s.euler_rad), s.omega_rad_s, s.specific_force_m_s2)
        for esc, raw in zip(escs, command.raw):
            esc.command(raw, t)
        twin.set_rotor_speeds([esc.step(t, DT) for esc in escs])
        twin.do_step(DT)
        t_log.append(t)
        z_log.append(twin.state[2])
    return np.array(t_log), np.array(z_log)


def test_half_metre_depth_step_on_the_twin():
    """zeta = 0.5 design: the overshoot stays below the linear theory's 16.3 % (the quadratic
    drag only adds damping) but well above zero; it settles no later than the theory says;
    it settles (W - B)/K_p above the reference (no gravity compensation in (21))."""
    config = default_config().replace(line4_damping="linear").with_axis("depth", zeta=0.5)   # the design exactly
    gains, p = config.gains()["depth"], config.plant
    t, z = run_depth_step(config, seed=1)
    overshoot, settle, final = step_metrics(t, z, 0.5)
    assert 0.5 * step_overshoot(0.5) < overshoot <= step_overshoot(0.5) + 0.015
    assert settle <= 1.1 * theory_settling(gains.omega_n, 0.5)
    offset = (p["m"] - p["rho"] * p["volume"]) * p["g"] / gains.K_p        # m, negative: above
    # up to ~1 cm more: near zero thrust the command noise flips the rotor direction and
    # the ESC lag averages the rpm, and F ~ n|n| of a averaged n is smaller than the mean F
    assert final - 1.0 == pytest.approx(offset, abs=0.015)
    assert np.all(np.abs(np.diff(z)) < 0.01)                              # no chatter, < 1 m/s
