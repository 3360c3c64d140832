"""NumPy twin of the plant FMU: the same equations as fmus/UDrobot/model.c, written again.

It is the reference the FMU is tested against, and a readable statement of the
model (Fossen notation, SI units, the paper's equation numbers).  Parameters use
the names of bench/udrobot.toml [plant]; inputs are the four signed rotor speeds
(rpm) and a ``Payload``.  Unlike the FMU (z0 = 1 m), the default initial eta is 0.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from . import params
from .canbus.attitude import rotation_n_to_b
from .fmu.variables import OUTPUTS, Payload

ETA = ("x", "y", "z", "phi", "theta", "psi")


def cross(a, b) -> np.ndarray:
    """a x b for 3-vectors (np.cross is slow on tiny arrays)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def skew(a: np.ndarray) -> np.ndarray:
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rotation_i_to_b(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_I^B of (1): coordinates in {i} -> coordinates in {b} (:func:`bench.canbus.attitude.rotation_n_to_b`)."""
    return np.array(rotation_n_to_b(phi, theta, psi)).reshape(3, 3)


def allocation(alpha: float, x_bar: float, y_bar: float) -> np.ndarray:
    """B(alpha) of (15): tau = B F, columns = thrusters 1..4."""
    s, c = math.sin(alpha), math.cos(alpha)
    return np.array([[-s, s, s, -s],
                     [0.0, 0.0, 0.0, 0.0],
                     [c, c, c, c],
                     [-c * y_bar, -c * y_bar, c * y_bar, c * y_bar],
                     [c * x_bar, -c * x_bar, -c * x_bar, c * x_bar],
                     [s * y_bar, -s * y_bar, s * y_bar, -s * y_bar]])


def rigid_body(mass: float, r: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """[[m I_3, -m S(r)], [m S(r), I_o]], the form of M_RB in (6)."""
    return np.block([[mass * np.eye(3), -mass * skew(r)], [mass * skew(r), inertia]])


def submerged_fraction(z: float, height: float) -> float:
    """Share of the hull under water: 0 above z = -height/2, 1 below +height/2, C1 smooth."""
    s = z / height + 0.5
    return 0.0 if s <= 0.0 else 1.0 if s >= 1.0 else s * s * (3.0 - 2.0 * s)


def submerged_integral(z: float, height: float) -> float:
    """Integral of submerged_fraction from -height/2 to z (m): the hull's buoyancy potential / B."""
    s = z / height + 0.5
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return height * 0.5 + (z - height * 0.5)
    return height * (s ** 3 - 0.5 * s ** 4)


class Twin:
    """The plant in NumPy: ``derivatives(state, n_rpm)``, ``step(h)`` (one RK4 step), ``do_step(h)``."""

    def __init__(self, parameters: Mapping[str, float] | None = None, start: Mapping[str, float] | None = None,
                 *, h_int: float = 1e-3):
        self.p = params.load().values("plant")
        for key, value in (parameters or {}).items():
            if key not in self.p:
                raise ValueError(f"Twin parameters: {key!r} is not a [plant] parameter of bench/udrobot.toml")
            self.p[key] = float(value)
        if not 0.0 < h_int <= 1e-3:
            raise ValueError(f"Twin h_int = {h_int} s: expected 0 < h_int <= 0.001")
        self.h_int = h_int
        self.state = np.zeros(12)
        for key, value in (start or {}).items():
            if key not in ETA:
                raise ValueError(f"Twin start: {key!r} is not one of {', '.join(ETA)}")
            self.state[ETA.index(key)] = float(value)
        self.n_rpm = np.zeros(4)
        self.F_ext_n, self.M_ext_b = np.zeros(3), np.zeros(3)
        self.time_s = 0.0
        self.set_payload(None)

    # ---------------------------------------------------------------- inputs

    def set_rotor_speeds(self, n_rpm: Sequence[float]) -> None:
        self.n_rpm = np.array(n_rpm, dtype=float)

    def set_disturbance(self, F_ext_n_N: Sequence[float], M_ext_b_Nm: Sequence[float]) -> None:
        """External disturbance held until the next call: a force in {n} at the body origin (N)
        and a moment in {b} (N m), as the FMU inputs F_ext_x..z and M_ext_x..z."""
        self.F_ext_n, self.M_ext_b = np.array(F_ext_n_N, dtype=float), np.array(M_ext_b_Nm, dtype=float)

    def set_payload(self, payload: Payload | None) -> None:
        """Attach or release; recomputes what depends on the payload (M, M^-1, restoring terms)."""
        p = self.p
        m_pay, V_pay, x, y, z, ma, Kq = (0.0,) * 7 if payload is None else payload.values()
        r_pay, r_com = np.array([x, y, z]), np.array([p["r_com_x"], p["r_com_y"], p["r_com_z"]])
        I_o = np.diag([p["Ixx"], p["Iyy"], p["Izz"]])
        point = (m_pay + ma) * (r_pay @ r_pay * np.eye(3) - np.outer(r_pay, r_pay))
        M_A = np.diag([p["X_udot"], p["Y_vdot"], p["Z_wdot"], p["Ixx"], p["Iyy"], p["Izz"]])   # (9)
        self.M = rigid_body(p["m"], r_com, I_o) + M_A + rigid_body(m_pay + ma, r_pay, point)  # (6) + (9) + payload
        self.M_inv = np.linalg.inv(self.M)
        g = p["g"]
        self.W = (p["m"] + m_pay) * g
        self.W_rcom = (p["m"] * r_com + m_pay * r_pay) * g
        self.B_hull = p["rho"] * p["volume"] * g
        self.B_hull_rcob = self.B_hull * np.array([p["r_cob_x"], p["r_cob_y"], p["r_cob_z"]])
        self.B_pay = p["rho"] * V_pay * g
        self.B_pay_r = self.B_pay * r_pay
        self.r_pay, self.Kq_pay = r_pay, Kq
        self.B = allocation(p["alpha"], p["x_bar"], p["y_bar"])
        self.K_l = np.array([p[k] for k in ("K_lu", "K_lv", "K_lw", "K_lp", "K_lq", "K_lr")])
        self.K_q = np.array([p[k] for k in ("K_qu", "K_qv", "K_qw", "K_qp", "K_qq", "K_qr")])

    # ---------------------------------------------------------------- the model

    def thrust(self, z: float, n_rpm: np.ndarray) -> np.ndarray:
        """F_i = K n_i |n_i| (K_f forward, K_r reverse), times the submerged fraction (N)."""
        p = self.p
        K = np.where(n_rpm >= 0.0, p["K_f"], p["K_r"])
        return submerged_fraction(z, p["height"]) * K * n_rpm * np.abs(n_rpm)

    def forces(self, state: np.ndarray, n_rpm: np.ndarray) -> tuple[np.ndarray, float]:
        """Generalized force on nu (N, N m) except C(nu) nu, and the contact flag."""
        p = self.p
        phi, theta, psi = state[3:6]
        v1, w = state[6:9], state[9:12]
        R = rotation_i_to_b(phi, theta, psi)
        e = R[:, 2]                                          # NED down in {b}
        s = submerged_fraction(state[2], p["height"])
        tau = self.B @ self.thrust(state[2], n_rpm)          # (15)
        # restoring -g(R_I^B) of (12)-(14)
        tau[:3] += (self.W - s * self.B_hull - self.B_pay) * e
        tau[3:] += cross(self.W_rcom - s * self.B_hull_rcob - self.B_pay_r, e)
        tau[:3] += R @ self.F_ext_n                          # external disturbances (FMU inputs)
        tau[3:] += self.M_ext_b
        # tether (20): generalized force on psi, T(eta_2)^-T (0, 0, tau_cable) in {b}
        cable = -p["tether_k"] * (psi - p["tether_psi0"]) + p["tether_bias"]
        tau[4] += cable * math.sin(phi) / math.cos(theta)
        tau[5] += cable * math.cos(phi) / math.cos(theta)
        # payload drag at its position
        if self.Kq_pay > 0.0:
            vp = v1 + cross(w, self.r_pay)
            Fp = -self.Kq_pay * np.linalg.norm(vp) * vp
            tau[:3] += Fp
            tau[3:] += cross(self.r_pay, Fp)
        # floor: spring-damper at the skid point that only pushes, viscous friction along the floor
        contact = 0.0
        rs = np.array([0.0, 0.0, p["skid_z"]])
        penetration = state[2] + e @ rs - p["floor_depth"]
        if penetration > 0.0:
            vn = R.T @ (v1 + cross(w, rs))
            normal = p["floor_k"] * penetration + p["floor_c"] * vn[2]
            Fb = R @ np.array([-p["floor_c"] * vn[0], -p["floor_c"] * vn[1], -normal if normal > 0.0 else 0.0])
            tau[:3] += Fb
            tau[3:] += cross(rs, Fb)
            contact = 1.0
        nu = state[6:]
        tau -= (self.K_l + self.K_q * np.abs(nu)) * nu      # D(nu) nu of (11) and the linear term
        return tau, contact

    def coriolis(self, nu: np.ndarray) -> np.ndarray:
        """C(nu) nu = (C_RB (7) + C_A (10)) nu = (nu_2 x a, nu_1 x a + nu_2 x b), (a, b) = M nu."""
        ab = self.M @ nu
        a, b, v1, w = ab[:3], ab[3:], nu[:3], nu[3:]
        return np.concatenate([cross(w, a), cross(v1, a) + cross(w, b)])

    def derivatives(self, state: np.ndarray, n_rpm: Sequence[float] | None = None) -> np.ndarray:
        """d(eta, nu)/dt from (4) and (16)."""
        n = self.n_rpm if n_rpm is None else np.asarray(n_rpm, dtype=float)
        phi, theta = state[3], state[4]
        R = rotation_i_to_b(phi, theta, state[5])
        p, q, r = state[9:12]
        sf, cf, ct = math.sin(phi), math.cos(phi), math.cos(theta)
        eta1_dot = R.T @ state[6:9]                                        # (4), R_I^B inverse
        eta2_dot = np.array([p + (q * sf + r * cf) * math.tan(theta),     # (4), T(eta_2)^-1 of (2)
                             q * cf - r * sf,
                             (q * sf + r * cf) / ct])
        tau, _ = self.forces(state, n)
        nu_dot = self.M_inv @ (tau - self.coriolis(state[6:]))             # (16)
        return np.concatenate([eta1_dot, eta2_dot, nu_dot])

    # ---------------------------------------------------------------- integration

    def step(self, h: float) -> None:
        """One classical RK4 step of h seconds."""
        x, f = self.state, self.derivatives
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        self.state = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def do_step(self, h: float) -> None:
        """Advance h seconds in equal RK4 steps of at most h_int, as the FMU's doStep."""
        n = max(1, math.ceil(h / self.h_int - 1e-9))
        for _ in range(n):
            self.step(h / n)
        self.time_s += h

    # ---------------------------------------------------------------- what the FMU reports

    def outputs(self) -> np.ndarray:
        """The FMU's outputs at the current state, in the order of OUTPUTS."""
        p, x = self.p, self.state
        dx = self.derivatives(x)
        R = rotation_i_to_b(*x[3:6])
        e = R[:, 2]
        f = dx[6:9] + cross(x[9:12], x[6:9]) - p["g"] * e                # specific force a - g
        depth = x[2] + e @ np.array([p["sensor_x"], p["sensor_y"], p["sensor_z"]])
        pressure = p["p_atm"] + p["rho"] * p["g"] * max(depth, 0.0)
        gripper = x[:3] + R.T @ np.array([p["gripper_x"], p["gripper_y"], p["gripper_z"]])
        _, contact = self.forces(x, self.n_rpm)
        out = np.concatenate([x, dx[6:], f, [depth, pressure], self.thrust(x[2], self.n_rpm), gripper, [contact]])
        assert out.shape == (len(OUTPUTS),)
        return out

    def energy(self, state: np.ndarray | None = None) -> float:
        """Kinetic plus potential energy (J) with the thrusters off: gravity, buoyancy, tether, floor spring.

        With the thrusters off dE/dt = -(damping, drag, floor damper and friction) <= 0; near the
        surface this holds only for r_cob = 0 (the breaching hull is not tracked in attitude)."""
        p = self.p
        x = self.state if state is None else state
        e = rotation_i_to_b(*x[3:6])[:, 2]
        nu = x[6:]
        kinetic = 0.5 * nu @ self.M @ nu
        gravity = -(self.W * x[2] + e @ self.W_rcom)                      # -W z of the centre of mass
        hull = self.B_hull * submerged_integral(x[2], p["height"]) + e @ self.B_hull_rcob
        payload = self.B_pay * x[2] + e @ self.B_pay_r
        tether = 0.5 * p["tether_k"] * (x[5] - p["tether_psi0"]) ** 2 - p["tether_bias"] * x[5]
        penetration = max(0.0, x[2] + p["skid_z"] * e[2] - p["floor_depth"])
        floor = 0.5 * p["floor_k"] * penetration ** 2
        return float(kinetic + gravity + hull + payload + tether + floor)
