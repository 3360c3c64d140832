"""Physics of the plant FMU against closed-form answers: each test can fail if the model is wrong."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.fmu import Payload, Plant
from bench.twin import Twin
from support.fmu import PLANT, col, neutral, run

P = PLANT
G, RHO = P["g"], P["rho"]
SA, CA = math.sin(P["alpha"]), math.cos(P["alpha"])
XB, YB = P["x_bar"], P["y_bar"]
#: B(alpha) of (15), written out again from the paper
B = np.array([[-SA, SA, SA, -SA],
              [0, 0, 0, 0],
              [CA, CA, CA, CA],
              [-CA * YB, -CA * YB, CA * YB, CA * YB],
              [CA * XB, -CA * XB, -CA * XB, CA * XB],
              [SA * YB, -SA * YB, SA * YB, -SA * YB]])


def mass_matrix() -> np.ndarray:
    """M = M_RB (6) + M_A (9) of the vehicle without payload, r_com = (0, 0, r_com_z)."""
    m, zg = P["m"], P["r_com_z"]
    M = np.diag([m + P["X_udot"], m + P["Y_vdot"], m + P["Z_wdot"], 2 * P["Ixx"], 2 * P["Iyy"], 2 * P["Izz"]])
    M[0, 4] = M[4, 0] = m * zg       # -m S(r_com) and m S(r_com) for r_com = (0, 0, zg)
    M[1, 3] = M[3, 1] = -m * zg
    return M


def quadratic_root(force: float, K_l: float, K_q: float) -> float:
    """w with K_l w + K_q w |w| = force."""
    return math.copysign((-K_l + math.sqrt(K_l ** 2 + 4 * K_q * abs(force))) / (2 * K_q), force)


def test_zero_thrust_and_neutral_trim_is_an_equilibrium(fmu_path):
    with Plant(fmu_path, neutral(tether_psi0=0.7), start={"x": 0.3, "y": -0.2, "z": 1.0, "psi": 0.7}) as plant:
        run(plant, 10.0)
        out = plant.outputs
        np.testing.assert_allclose(out.eta, [0.3, -0.2, 1.0, 0.0, 0.0, 0.7], atol=1e-12)
        np.testing.assert_allclose(out.nu, 0.0, atol=1e-12)
        assert (out.f_x, out.f_y, out.f_z) == pytest.approx((0.0, 0.0, -G), abs=1e-12)   # an IMU at rest
        depth = 1.0 + P["sensor_z"]
        assert out.depth == pytest.approx(depth) and out.pressure == pytest.approx(P["p_atm"] + RHO * G * depth)


@pytest.mark.parametrize("n_rpm", [600.0, -600.0])
def test_heave_terminal_velocity_balances_thrust_net_weight_and_damping(fmu_path, n_rpm):
    thrust = 4 * CA * (P["K_f"] if n_rpm > 0 else P["K_r"]) * n_rpm * abs(n_rpm)   # along +z (down)
    net_weight = (P["m"] - RHO * P["volume"]) * G
    w_terminal = quadratic_root(thrust + net_weight, P["K_lw"], P["K_qw"])           # F + (W - B) = K_l w + K_q w|w|
    with Plant(fmu_path, {"floor_depth": 1000.0}, start={"z": 100.0}) as plant:
        plant.set_rotor_speeds([n_rpm] * 4)
        run(plant, 10.0)
        assert plant.outputs.w == pytest.approx(w_terminal, rel=1e-3)   # within 0.1 % (the issue asks 1 %)
        assert abs(plant.outputs.theta) < 1e-12 and abs(plant.outputs.u) < 1e-12


@pytest.mark.parametrize("i", range(4))
def test_a_unit_thrust_on_each_thruster_produces_its_column_of_B(fmu_path, i):
    for n, sign in ((math.sqrt(1.0 / P["K_f"]), 1.0), (-math.sqrt(1.0 / P["K_r"]), -1.0)):
        with Plant(fmu_path, neutral(), start={"z": 5.0}) as plant:
            speeds = [0.0] * 4
            speeds[i] = n
            plant.set_rotor_speeds(speeds)
            plant.do_step(1e-6)   # nu stays ~1e-6: Coriolis and damping are negligible
            out = plant.outputs
            thrust = [out[f"thrust{k + 1}"] for k in range(4)]
            np.testing.assert_allclose(thrust, np.eye(4)[i] * sign, atol=1e-9)
            nu_dot = np.array([out.du, out.dv, out.dw, out.dp, out.dq, out.dr])
            np.testing.assert_allclose(mass_matrix() @ nu_dot, sign * B[:, i], atol=2e-5)


def test_t200_thrust_curve():
    with Plant(None) as plant:
        plant.set_rotor_speeds([3533.0, -3533.0, 0.0, 1000.0])
        plant.do_step(0.001)
        out = plant.outputs
        assert out.thrust1 == pytest.approx(51.0, rel=0.01)            # T200 at 16 V
        assert out.thrust2 == pytest.approx(-P["K_r"] * 3533.0 ** 2)   # reverse is weaker
        assert out.thrust3 == 0.0 and out.thrust4 == pytest.approx(P["K_f"] * 1e6)


def test_a_payload_changes_the_net_weight_by_m_minus_rho_V_g(fmu_path):
    bottle = Payload(mass_kg=0.77, volume_m3=0.00075, position_b_m=(0.0, 0.0, P["gripper_z"]))
    extra = (bottle.mass_kg - RHO * bottle.volume_m3) * G
    with Plant(fmu_path, neutral(), start={"z": 5.0}) as plant:
        plant.set_payload(bottle)
        plant.do_step(1e-6)
        assert plant.outputs.dw == pytest.approx(extra / (P["m"] + P["Z_wdot"] + bottle.mass_kg), rel=1e-4)
    # hovering: an upward thrust of exactly (m - rho V) g holds the robot still
    n = -math.sqrt(extra / (4 * CA * P["K_r"]))
    with Plant(fmu_path, neutral(), start={"z": 5.0}) as plant:
        plant.set_payload(bottle)
        plant.set_rotor_speeds([n] * 4)
        run(plant, 3.0)
        assert abs(plant.outputs.w) < 1e-12 and abs(plant.outputs.z - 5.0) < 1e-12


def _peaks(x: np.ndarray) -> np.ndarray:
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    return x[i]


@pytest.mark.parametrize("axis, offset, trim", [
    ("phi", {"r_com_y": 0.005}, math.atan2(0.005, P["r_com_z"])),     # CoM to starboard: rolls to starboard
    ("theta", {"r_com_x": 0.004}, -math.atan2(0.004, P["r_com_z"])),  # CoM forward: nose down
])
def test_free_decay_is_damped_and_returns_to_the_trim_of_the_com_offset(fmu_path, axis, offset, trim):
    with Plant(fmu_path, neutral(**offset), start={"z": 5.0, axis: trim + 0.5}) as plant:
        angle = col(run(plant, 80.0), axis) - trim
    peaks = _peaks(angle)
    assert len(peaks) > 5 and np.all(np.diff(peaks) < 0)    # oscillates, every swing smaller
    assert abs(angle[-1]) < 1e-3 and abs(angle).max() <= 0.5 + 1e-9


def test_an_off_centre_payload_gives_the_roll_offset_of_the_grasp(fmu_path):
    """Section 6: a load off the centre line rolls the robot; here it also trims the +0.5 N buoyancy."""
    net = (RHO * P["volume"] - P["m"])                          # kg of net buoyancy of the hull
    y = 0.1
    load = Payload(mass_kg=0.3, volume_m3=(0.3 - net) / RHO, position_b_m=(0.0, y, P["gripper_z"]))
    lever_y = net * y
    lever_z = P["m"] * P["r_com_z"] + net * P["gripper_z"]
    with Plant(fmu_path, {"floor_depth": 1000.0}, start={"z": 5.0}) as plant:
        plant.set_payload(load)
        rows = run(plant, 80.0)
    assert col(rows, "phi")[-1] == pytest.approx(math.atan2(lever_y, lever_z), abs=2e-4)   # about 0.04 rad
    assert abs(col(rows, "z")[-1] - 5.0) < 0.05


def test_the_cable_torque_drives_yaw_as_modelled(fmu_path):
    """(20) for the level robot: 2 Izz psi'' = tau_cable(psi) - K_qr |psi'| psi' - K_lr psi'."""
    k, bias = 0.05, 1.0                                           # Figure 10 uses tau_cable = 1 N m
    with Plant(fmu_path, neutral(tether_k=k, tether_bias=bias), start={"z": 5.0}) as plant:
        psi_fmu = col(run(plant, 10.0), "psi")

    def f(s):
        psi, r = s
        return np.array([r, (-k * psi + bias - P["K_qr"] * abs(r) * r - P["K_lr"] * r) / (2 * P["Izz"])])

    s, h, psi_ref = np.zeros(2), 1e-3, []
    for step in range(10000):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if step % 10 == 9:
            psi_ref.append(s[0])
    np.testing.assert_allclose(psi_fmu, psi_ref, atol=1e-9)
    assert psi_fmu[-1] > 1.0                                      # the bias turns the robot


def test_the_floor_stops_the_robot_and_never_holds_it(fmu_path):
    n = 2000.0
    thrust = 4 * CA * P["K_f"] * n * n
    net = thrust + (P["m"] - RHO * P["volume"]) * G
    with Plant(fmu_path, start={"z": 1.0}) as plant:
        plant.set_rotor_speeds([n] * 4)
        rows = run(plant, 8.0)
        out = plant.outputs
        assert out.contact == 1.0 and abs(out.w) < 1e-9
        assert out.z + P["skid_z"] - P["floor_depth"] == pytest.approx(net / P["floor_k"], rel=1e-6)
        assert col(rows, "z").max() + P["skid_z"] - P["floor_depth"] < 0.06   # the impact at ~1 m/s sinks 4 cm
        plant.set_rotor_speeds([0.0] * 4)                          # +0.5 N buoyancy lifts it off
        run(plant, 3.0)
        assert plant.outputs.contact == 0.0 and plant.outputs.w < 0.0


def test_the_robot_cannot_fly(fmu_path):
    n = -3533.0
    up = 4 * CA * P["K_r"] * n * n
    with Plant(fmu_path, start={"z": 0.5}) as plant:
        plant.set_rotor_speeds([n] * 4)
        run(plant, 100.0)                                          # bobbing at the surface is lightly damped
        z = plant.outputs.z
        assert abs(plant.outputs.w) < 1e-4
    # equilibrium: s(z) (B + T) = W with the smooth submerged fraction s of the hull
    s = P["m"] * G / (RHO * P["volume"] * G + up)
    zeta = 0.5
    for _ in range(60):   # smoothstep inverse by bisection
        zeta += (0.5 if zeta * zeta * (3 - 2 * zeta) < s else -0.5) * 0.5 ** (_ + 1)
    assert z == pytest.approx((zeta - 0.5) * P["height"], abs=1e-6)
    assert -P["height"] / 2 < z < 0.0


def test_with_thrust_off_kinetic_plus_potential_energy_never_increases(fmu_path):
    parameters = {"tether_k": 0.05, "tether_bias": 0.2}
    load = Payload(mass_kg=0.5, volume_m3=0.0002, position_b_m=(0.03, -0.02, 0.25), added_mass_kg=0.1, drag_Kq=1.0)
    start = {"z": 1.0, "phi": 0.5, "theta": -0.3, "psi": 0.2}
    twin = Twin(parameters, start)
    twin.set_payload(load)
    contact = []
    with Plant(fmu_path, parameters, start) as plant:
        plant.set_payload(load)
        energy = [twin.energy(plant.outputs.values[:12])]
        for _ in range(1000):
            plant.do_step(0.01)
            energy.append(twin.energy(plant.outputs.values[:12]))
            contact.append(plant.outputs.contact)
    energy = np.array(energy)
    assert any(contact)                                           # the payload sinks it onto the floor
    assert np.all(np.diff(energy) <= 1e-9 * np.abs(energy[1:]))
    assert energy[-1] < energy[0] - 0.1                           # and the damping does take some


def test_without_damping_the_energy_is_conserved(fmu_path):
    """C(nu) must be skew-symmetric and g, the tether and the surface must derive from the potential."""
    undamped = {k: 0.0 for k in P if k.startswith(("K_l", "K_q"))}
    parameters = {**undamped, "tether_k": 0.05, "tether_bias": 0.2}
    load = Payload(mass_kg=0.1, volume_m3=0.0003, position_b_m=(0.03, -0.02, 0.25), added_mass_kg=0.1)   # a float
    start = {"z": 0.6, "phi": 0.5, "theta": -0.3, "psi": 0.2}
    twin = Twin(parameters, start)
    twin.set_payload(load)
    with Plant(fmu_path, parameters, start) as plant:
        plant.set_payload(load)
        e0 = twin.energy(plant.outputs.values[:12])
        rows = run(plant, 10.0)
    energy = np.array([twin.energy(row[:12]) for row in rows])
    kinetic = max(0.5 * row[6:12] @ twin.M @ row[6:12] for row in rows)
    assert kinetic > 0.5                                          # it does move (and breaches the surface)
    assert col(rows, "z").min() < 0.1
    np.testing.assert_allclose(energy, e0, atol=1e-6 * kinetic)


def test_a_constant_external_moment_moves_the_yaw_equilibrium_by_M_over_K(fmu_path):
    """The tether (20) holds yaw with stiffness tether_k; a constant yaw moment M_ext_z moves the
    equilibrium by M / tether_k (level robot, so the moment in {b} is the moment on psi)."""
    k, m_z = 0.4, 0.06                                           # N m/rad, N m
    with Plant(fmu_path, neutral(tether_k=k, tether_bias=0.0), {"z": 1.0}) as plant:
        plant.set_disturbance((0.0, 0.0, 0.0), (0.0, 0.0, m_z))
        rows = run(plant, 120.0)
    psi = col(rows, "psi")
    assert psi[-1] == pytest.approx(m_z / k, rel=1e-3)
    assert np.ptp(psi[-500:]) < 1e-4                             # settled


def test_a_constant_external_force_pushes_to_the_speed_where_damping_balances_it(fmu_path):
    """A horizontal force F in {n} on a level robot: steady surge speed where K_l u + K_q u|u| = F."""
    force = 2.0                                                   # N, north
    with Plant(fmu_path, neutral(), {"z": 1.0}) as plant:
        plant.set_disturbance((force, 0.0, 0.0), (0.0, 0.0, 0.0))
        rows = run(plant, 60.0)
    K_l, K_q = PLANT["K_lu"], PLANT["K_qu"]
    u_expected = (-K_l + np.sqrt(K_l ** 2 + 4 * K_q * force)) / (2 * K_q)
    assert col(rows, "u")[-1] == pytest.approx(u_expected, rel=2e-3)
    assert col(rows, "x")[-1] > 0.5 * u_expected * 60.0           # it travelled north
