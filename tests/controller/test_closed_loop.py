"""Closed loop on the decoupled model (17)-(20): step responses as the design predicts.

The plant here is the paper's simplified model, one second-order subsystem per
axis with the robot's parameters, physical signs (damping and restoring oppose
motion):

    (m + Z_wdot) z'' = F_Z - K_lw z' - K_qw |z'| z' + (W - B)                (18)
    2 I_xx phi''     = tau_X - K_lp phi' - K_qp |phi'| phi' - BG W sin(phi)   (19)
    2 I_yy theta''   = tau_Y - K_lq theta' - K_qq |theta'| theta' - BG W sin(theta)   (17)
    2 I_zz psi''     = tau_Z - K_lr psi' - K_qr |psi'| psi' + tau_cable(psi)  (20)

integrated with RK4 (2 ms) between the controller's 10 ms samples.  The sensors are
ideal (quaternion, gyro rates by (2), specific force, pressure at the sensor port);
the applied wrench is what the RawCommand values produce through the T200 curve
and B(alpha) (15), so quantisation and the dead-band jump are in the loop.

Theory compared against: the linear closed loop (m + K_m) x'' + (K_v + K_l) x' +
(K_p + K) x = (K_p + k) x_d of Algorithm 1, i.e. overshoot exp(-pi zeta/sqrt(1-zeta^2))
and the 2 % settling time of that second-order response (4/(zeta omega_n) is its
usual estimate), and without acceleration feedback zeta' = zeta sqrt((m+K_m)/m),
omega_n' = omega_n sqrt((m+K_m)/m).
"""
import math

import numpy as np
import pytest

from bench import t200
from bench.controller.config import default_config
from bench.controller.core import Controller, Mode, Setpoint
from bench.controller.gains import AXES, axis_models, closed_loop, settling_time, step_overshoot
from support.closed_loop import step_metrics, theory_settling

DT = 0.01          # controller sample period (s), the bench's communication step
H = 0.002          # plant integration step (s)


class DecoupledPlant:
    """Eqs. (17)-(20) with the robot's parameters; state (x, x') per axis in AXES order."""

    def __init__(self, plant, *, quadratic=True, x0=(0.0, 0.0, 0.0, 0.0)):
        self.p = plant
        models = axis_models(plant)
        self.inertia = [models[a].inertia for a in AXES]
        self.lin = [models[a].linear_damping for a in AXES]
        self.quad = [models[a].quadratic_damping if quadratic else 0.0 for a in AXES]
        self.bgw = plant["m"] * plant["g"] * (plant["r_com_z"] - plant["r_cob_z"])
        self.w_minus_b = (plant["m"] - plant["rho"] * plant["volume"]) * plant["g"]
        self.x = list(x0)
        self.v = [0.0] * 4
        self.t = 0.0

    def restoring(self, i, x):
        if i == 0:
            return self.w_minus_b
        if i in (1, 2):
            return -self.bgw * math.sin(x)
        return -self.p["tether_k"] * (x - self.p["tether_psi0"]) + self.p["tether_bias"]

    def accel(self, i, x, v, u):
        return (u - self.lin[i] * v - self.quad[i] * abs(v) * v + self.restoring(i, x)) / self.inertia[i]

    def step(self, wrench, duration):
        for _ in range(round(duration / H)):
            for i in range(4):
                x, v, u = self.x[i], self.v[i], wrench[i]
                k1x, k1v = v, self.accel(i, x, v, u)
                k2x, k2v = v + H / 2 * k1v, self.accel(i, x + H / 2 * k1x, v + H / 2 * k1v, u)
                k3x, k3v = v + H / 2 * k2v, self.accel(i, x + H / 2 * k2x, v + H / 2 * k2v, u)
                k4x, k4v = v + H * k3v, self.accel(i, x + H * k3x, v + H * k3v, u)
                self.x[i] = x + H / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
                self.v[i] = v + H / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        self.t += duration


def quaternion(phi, theta, psi):
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def R_bn(phi, theta, psi):
    c, s = math.cos, math.sin
    return np.array([
        [c(psi) * c(theta), -s(psi) * c(phi) + c(psi) * s(theta) * s(phi),
         s(psi) * s(phi) + c(psi) * c(phi) * s(theta)],
        [s(psi) * c(theta), c(psi) * c(phi) + s(phi) * s(theta) * s(psi),
         -c(psi) * s(phi) + s(theta) * s(psi) * c(phi)],
        [-s(theta), c(theta) * s(phi), c(theta) * c(phi)],
    ])


def sensors(plant, wrench):
    """ahrs.Solution fields and the static pressure for the plant's state (ideal sensors)."""
    p = plant.p
    z, phi, theta, psi = plant.x
    _, dphi, dtheta, dpsi = plant.v
    gyro = (dphi - math.sin(theta) * dpsi,                                    # eq. (2)
            math.cos(phi) * dtheta + math.cos(theta) * math.sin(phi) * dpsi,
            -math.sin(phi) * dtheta + math.cos(theta) * math.cos(phi) * dpsi)
    R = R_bn(phi, theta, psi)
    a_down = plant.accel(0, z, plant.v[0], wrench[0])
    f = R.T @ np.array([0.0, 0.0, a_down - p["g"]])                           # specific force in {b}
    r_s = np.array([p["sensor_x"], p["sensor_y"], p["sensor_z"]])
    pressure = p["p_atm"] + p["rho"] * p["g"] * (z + (R @ r_s)[2])
    return quaternion(phi, theta, psi), gyro, f, pressure


def applied_wrench(controller, raw):
    """The wrench the four RawCommand values produce: T200 curve, thrust F = K n|n|, rows of B."""
    esc, p = controller.config.esc, controller.config.plant
    thrust = []
    for cmd in raw:
        n = t200.rpm_from_command(t200.unity_from_raw(cmd), esc)
        thrust.append((p["K_f"] if n >= 0 else p["K_r"]) * n * abs(n))
    return controller.allocator.rows @ np.array(thrust)


def run_step(config, axis, step, *, duration=15.0, quadratic=False, x0=(0.5, 0.0, 0.0, 0.0)):
    """Step the reference of one axis at t = 1 s; returns (t, x of that axis, commands,
    x of all four axes)."""
    controller = Controller(config)
    plant = DecoupledPlant(config.plant, quadratic=quadratic, x0=x0)
    index = AXES.index(axis)
    wrench = np.zeros(4)
    times, xs, commands, states = [], [], [], []
    # start in equilibrium at x0 under the controller: settle for 1 s, then step
    for k in range(round(duration / DT)):
        t = k * DT
        refs = list(x0)
        if t >= 1.0:
            refs[index] += step
        setpoint = Setpoint(t, *refs, gripper_close=False, armed=True)
        controller.on_setpoint(setpoint)
        q, gyro, f, pressure = sensors(plant, wrench)
        controller.on_pressure(pressure)
        command = controller.on_ahrs(t, q, gyro, f)
        wrench = applied_wrench(controller, command.raw)
        times.append(t)
        xs.append(plant.x[index])
        states.append(list(plant.x))
        commands.append(command)
        plant.step(wrench, DT)
    return np.array(times), np.array(xs), commands, np.array(states)


STEPS = {"depth": 0.5, "roll": 0.2, "pitch": 0.2, "yaw": 0.5}     # m, rad
X0 = (0.5, 0.0, 0.0, 0.0)                                          # start 0.5 m deep, level
#: Stated tolerances against the linear second-order theory: overshoot within 1.5
#: percentage points (the 5 Hz acceleration filter and the 10 ms sampling are not in
#: the theory), 2 % settling time within 10 %.
OVERSHOOT_TOL, SETTLING_TOL = 0.015, 0.10


@pytest.fixture(scope="module")
def base():
    """Algorithm 1 with line 4 subtracting the linear damping: the loop has exactly the design's
    (omega_n, zeta), so the theory of the design can be checked (the shipped reading, as printed,
    subtracts the quadratic coefficient: ``test_the_shipped_reading_of_line_4_...``)."""
    return default_config().replace(line4_damping="linear")


@pytest.mark.parametrize("acceleration_feedback", [True, False], ids=["with_Km", "without_Km"])
@pytest.mark.parametrize("zeta", [0.5, 0.8])
@pytest.mark.parametrize("axis", AXES)
def test_step_response_matches_the_design(base, axis, zeta, acceleration_feedback):
    config = base.with_axis(axis, zeta=zeta, acceleration_feedback=acceleration_feedback)
    gains, model = config.gains()[axis], axis_models(config.plant)[axis]
    designed = closed_loop(gains, model, acceleration_feedback=acceleration_feedback)
    if acceleration_feedback:
        assert designed == pytest.approx((gains.omega_n, zeta))
    else:   # theory of the ablation: same K_p, K_v on the bare inertia
        ratio = math.sqrt((model.inertia + gains.K_m) / model.inertia)
        assert designed == pytest.approx((gains.omega_n * ratio, zeta * ratio))
    # what the plant does: yaw also has the tether's stiffness, which the controller does not know
    unmodelled = config.plant["tether_k"] if axis == "yaw" else 0.0
    omega_n, zeta_cl = closed_loop(gains, model, acceleration_feedback=acceleration_feedback,
                                   unmodelled_stiffness=unmodelled)
    t, x, commands, _ = run_step(config, axis, STEPS[axis], x0=X0)
    overshoot, settle, _ = step_metrics(t, x, STEPS[axis])
    assert overshoot == pytest.approx(step_overshoot(zeta_cl), abs=OVERSHOOT_TOL)
    assert settle == pytest.approx(theory_settling(omega_n, zeta_cl), rel=SETTLING_TOL)
    if zeta_cl <= 0.55:   # where the textbook estimate 4/(zeta omega_n) holds
        assert settle == pytest.approx(settling_time(omega_n, zeta_cl), rel=SETTLING_TOL)
    assert all(c.mode == Mode.ACTIVE and c.saturation == 0 for c in commands[1:])


@pytest.mark.parametrize("axis", AXES)
def test_the_shipped_reading_of_line_4_overshoots_as_its_linear_loop_says(axis):
    """Line 4 as printed subtracts K_qi, the quadratic coefficient, from a linear gain: the loop's
    damping is below the design's zeta = 0.8, (K_v + K_l) / (2 sqrt((K_p + K)(m + K_m))), and a step
    overshoots as that damping says (depth: the paper's overshoot on 0.5 m changes, 6.1.1)."""
    config = default_config()
    assert config.line4_damping == "quadratic"
    gains, model = config.gains()[axis], axis_models(config.plant)[axis]
    assert gains.K_v == pytest.approx(2 * 0.8 * gains.omega_n * (model.inertia + gains.K_m) - model.quadratic_damping)
    unmodelled = config.plant["tether_k"] if axis == "yaw" else 0.0
    omega_n, zeta_cl = closed_loop(gains, model, unmodelled_stiffness=unmodelled)
    assert zeta_cl < 0.6                                             # 0.5 (depth, roll, pitch), 0.33 (yaw)
    t, x, commands, _ = run_step(config, axis, STEPS[axis], x0=X0)
    overshoot, _, final = step_metrics(t, x, STEPS[axis])   # (the 2 % settling time jumps by a half period
    assert overshoot == pytest.approx(step_overshoot(zeta_cl), abs=OVERSHOOT_TOL)   # near zeta 0.5: not checked)
    dc_gain = gains.K_p / (gains.K_p + unmodelled)                   # yaw: the tether the controller lacks
    assert final == pytest.approx(X0[AXES.index(axis)] + dc_gain * STEPS[axis], abs=0.02 * abs(STEPS[axis]))
    if axis == "depth":
        assert 0.12 < overshoot < 0.20


@pytest.mark.parametrize("axis", AXES)
def test_acceleration_feedback_slows_and_softens_as_theory_says(base, axis):
    """Removing K_m raises omega_n and zeta by sqrt((m + K_m)/m): less overshoot, earlier peak."""
    responses = {}
    for on in (True, False):
        t, x, _, _ = run_step(base.with_axis(axis, zeta=0.5, acceleration_feedback=on), axis, STEPS[axis], x0=X0)
        responses[on] = (step_metrics(t, x, STEPS[axis])[0], t[np.argmax(x * np.sign(STEPS[axis]))])
    model, gains = axis_models(base.plant)[axis], base.with_axis(axis, zeta=0.5).gains()[axis]
    ratio = math.sqrt((model.inertia + gains.K_m) / model.inertia)
    (os_on, peak_on), (os_off, peak_off) = responses[True], responses[False]
    assert os_off < os_on
    # peak time pi / omega_d scales by omega_d / omega_d'
    wd_on = gains.omega_n * math.sqrt(1 - 0.5**2)
    wd_off = gains.omega_n * ratio * math.sqrt(1 - (0.5 * ratio) ** 2)
    assert (peak_off - 1.0) / (peak_on - 1.0) == pytest.approx(wd_on / wd_off, rel=0.05)


@pytest.mark.parametrize("axis", AXES)
def test_quadratic_damping_only_adds_damping(base, axis):
    """On the full decoupled model (17)-(20) the quadratic drag, which the linear design
    leaves out, can only lower the overshoot; the loop still settles to the same value."""
    config = base.with_axis(axis, zeta=0.5)
    t, x_lin, _, _ = run_step(config, axis, STEPS[axis], x0=X0)
    t, x_quad, _, _ = run_step(config, axis, STEPS[axis], x0=X0, quadratic=True)
    os_lin, _, final_lin = step_metrics(t, x_lin, STEPS[axis])
    os_quad, _, final_quad = step_metrics(t, x_quad, STEPS[axis])
    unmodelled = config.plant["tether_k"] if axis == "yaw" else 0.0     # the tether, unknown to the controller
    _, zeta_cl = closed_loop(config.gains()[axis], axis_models(config.plant)[axis], unmodelled_stiffness=unmodelled)
    assert 0.0 < os_quad < os_lin <= step_overshoot(zeta_cl) + OVERSHOOT_TOL
    assert final_quad == pytest.approx(final_lin, abs=2e-3)


def test_depth_offset_is_the_net_buoyancy_over_K_p(base):
    """The paper's law has no gravity compensation: the depth settles (W - B)/K_p off the
    reference (upward, the robot is 0.5 N buoyant); the optional feedforward removes it."""
    p = base.plant
    w_minus_b = (p["m"] - p["rho"] * p["volume"]) * p["g"]
    t, x, _, _ = run_step(base, "depth", 0.5, x0=X0, quadratic=True)
    assert x[-1] - 1.0 == pytest.approx(w_minus_b / base.gains()["depth"].K_p, rel=0.02)
    t, x, _, _ = run_step(base.replace(buoyancy_feedforward=True), "depth", 0.5, x0=X0, quadratic=True)
    assert abs(x[-1] - 1.0) < 1e-3


def test_large_yaw_step_saturates_yaw_and_keeps_depth_and_attitude(base):
    """A yaw step far beyond the thrusters' small yaw authority (4 sin(alpha) y_bar per N of
    thrust): yaw torque is given up (SATURATION_YAW), depth and attitude are held."""
    config = base.with_axis("yaw", omega_b=4.0)
    t, x, commands, states = run_step(config, "yaw", 3.0, x0=X0, quadratic=True, duration=8.0)
    codes = [c.saturation for c in commands]
    assert codes.count(1) > 10 and 2 not in codes          # SATURATION_YAW, never ATTITUDE
    _, _, _, calm = run_step(config, "yaw", 0.0, x0=X0, quadratic=True, duration=8.0)   # no yaw step
    assert np.max(np.abs(states[:, 0] - calm[:, 0])) < 1e-3               # depth as without the step, m
    assert np.max(np.abs(states[:, 1:3])) < 0.01                          # roll, pitch held, rad
    assert x[-1] == pytest.approx(3.0, abs=0.05)            # it gets there, slower
