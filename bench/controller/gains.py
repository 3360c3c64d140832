"""Gains of the control law (21) by the paper's Algorithm 1 (pole placement).

Each decoupled subsystem of Section 3 is, linearised about rest, a mass-damper-spring

    m x'' + K_l x' + K x = tau          (17)-(20), quadratic damping dropped,

with ``m`` the subsystem's inertia (rigid plus added), ``K_l`` its linear damping and
``K`` its linear restoring stiffness.  The control law (21) with h_m(s) = K_m,

    tau = k x_d - (K_p e + K_v e') - K_m e'',        e = x - x_d,

closes the loop (for a constant reference) to

    (m + K_m) x'' + (K_v + K_l) x' + (K_p + K) x = (K_p + k) x_d,

a second-order system with natural frequency omega_n and damping
(K_v + K_l) / (2 sqrt((K_p + K)(m + K_m))), where

    omega_n = omega_b / sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2 + 2))   (Alg. 1, line 1)
    K_p     = (m + K_m) omega_n^2 - K                                        (Alg. 1, line 3)
    K_v     = 2 zeta omega_n (m + K_m) - K_qi                                (Alg. 1, line 4)

(with K_l in place of K_qi, ``Line4.LINEAR``, the damping is exactly zeta), and the
reference feedforward k = K gives unit DC gain.

Our reading of Algorithm 1 (stated here and in docs/controller.md):

- Line 1 converts the -3 dB bandwidth omega_b of the closed loop into its natural
  frequency omega_n; the "omega" of line 4 is this omega_n.
- ``m`` is the subsystem's inertia as (17)-(20) write it: for depth m + Z_wdot
  (rigid plus added mass, eq. 18: m + C_mz rho V), for roll, pitch and yaw 2 I_ii
  (rigid plus added inertia, which (9) takes equal to I_ii).
- Line 2 sets K_m = I_ii, i.e. the added inertia of the rotation.  The depth
  analogue is the added mass Z_wdot.  Both keep K_m / m < 1, so the acceleration
  loop has loop gain below one and stays stable whatever the actuator delay
  (small-gain argument), as the ESC lag and dead time of the bench require.
- Line 3's ``K`` is the linear restoring stiffness the controller's model has: roll and
  pitch m g (r_com_z - r_cob_z) (the metacentric term of (14) for small angles), depth 0,
  and yaw 0: the paper's controller has no cable model ("the value for the tau_cable is
  unknown", (20); "the cable torque that is not measured", Sec. 6, 7.2), so the tether's
  twist stiffness of the plant (``tether_k``) is a disturbance to it, never a gain.
- Line 4 subtracts ``K_qi``, "the quadratic coefficient for each axis".  Read as printed
  (``Line4.QUADRATIC``, the default), K_v = 2 zeta omega_n (m + K_m) - K_qi with K_qi the
  number of the quadratic damping coefficient of D(nu) (11): the algorithm the paper's robot
  flew.  The units disagree (N s^2/m^2 taken from N s/m), so the linear loop has less damping
  than zeta: (K_v + K_l) / (2 sqrt((K_p + K)(m + K_m))), about 0.5 for depth, roll and pitch
  and 0.33 for yaw at zeta 0.8: 14.5 % overshoot on a depth step in linear theory, near the
  paper's ~20 % on 0.5 m depth changes (6.1.1).  ``Line4.LINEAR`` subtracts the linear
  coefficient K_l instead: the loop then has exactly (omega_n, zeta) (1.5 % overshoot at
  zeta 0.8), the dimensionally consistent design.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Mapping

#: The four decoupled subsystems, in the order of the wrench [F_Z, tau_X, tau_Y, tau_Z].
AXES = ("depth", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class AxisModel:
    """Linearised model of one subsystem (17)-(20).

    Units for depth / rotations: ``inertia`` kg / kg m^2 (rigid + added),
    ``added`` kg / kg m^2 (the added part, used as K_m), ``stiffness`` N/m / N m/rad,
    ``linear_damping`` N s/m / N m s/rad, ``quadratic_damping`` N s^2/m^2 / N m s^2/rad^2.
    """

    name: str
    inertia: float
    added: float
    stiffness: float
    linear_damping: float
    quadratic_damping: float


@dataclass(frozen=True)
class Gains:
    """Gains of (21) for one subsystem.

    For depth (x in m, tau = F_Z in N): k, K_p in N/m, K_v in N s/m, K_m in kg.
    For roll/pitch/yaw (x in rad, tau in N m): k, K_p in N m/rad, K_v in N m s/rad,
    K_m in kg m^2.  ``omega_n`` (rad/s) and ``zeta`` are the design values.
    """

    k: float
    K_p: float
    K_v: float
    K_m: float
    omega_n: float
    zeta: float


class Line4(str, enum.Enum):
    """Which damping coefficient of the model line 4 of Algorithm 1 subtracts (K_qi)."""

    QUADRATIC = "quadratic"     # as printed: "K_qi is the quadratic coefficient for each axis"
    LINEAR = "linear"           # the linear coefficient K_l: the loop has exactly (omega_n, zeta)

    def coefficient(self, model: "AxisModel") -> float:
        """The value subtracted, N s/m (depth) or N m s/rad (rotations), as line 4 takes it."""
        return model.quadratic_damping if self is Line4.QUADRATIC else model.linear_damping


def natural_frequency(omega_b: float, zeta: float) -> float:
    """Natural frequency omega_n (rad/s) of a second-order loop of bandwidth omega_b (rad/s).

    Algorithm 1, line 1.
    """
    _require_positive(omega_b=omega_b, zeta=zeta)
    return omega_b / math.sqrt(1.0 - 2.0 * zeta**2 + math.sqrt(4.0 * zeta**4 - 4.0 * zeta**2 + 2.0))


def algorithm1(omega_b: float, zeta: float, model: AxisModel, line4: Line4 = Line4.QUADRATIC) -> Gains:
    """Gains of (21) for ``model`` by Algorithm 1 with design (omega_n, zeta).

    omega_b in rad/s, zeta dimensionless.  K_m is the model's added inertia.  ``line4`` says
    which damping coefficient line 4 subtracts (:class:`Line4`; with ``LINEAR`` the linear
    closed loop has exactly (omega_n, zeta)).
    """
    omega_n = natural_frequency(omega_b, zeta)          # line 1
    K_m = model.added                                   # line 2: K_m = I_ii (added inertia)
    m_eff = model.inertia + K_m
    K_p = m_eff * omega_n**2 - model.stiffness          # line 3
    K_v = 2.0 * zeta * omega_n * m_eff - Line4(line4).coefficient(model)  # line 4
    if K_p <= 0.0 or K_v <= 0.0:
        raise ValueError(
            f"{model.name}: omega_b={omega_b} rad/s, zeta={zeta} give K_p={K_p:.4g}, K_v={K_v:.4g}; "
            f"expected both > 0 (raise omega_b or zeta; line 4 subtracts the {Line4(line4).value} damping)"
        )
    return Gains(k=model.stiffness, K_p=K_p, K_v=K_v, K_m=K_m, omega_n=omega_n, zeta=zeta)


def axis_models(plant: Mapping[str, float]) -> dict[str, AxisModel]:
    """The four subsystem models from the robot's [plant] parameters (SI values)."""
    try:
        m, g = plant["m"], plant["g"]
        bg_w = m * g * (plant["r_com_z"] - plant["r_cob_z"])
        return {
            # (18): (m + C_mz rho V) z'' ... ; K_m = Z_wdot, no restoring stiffness.
            "depth": AxisModel("depth", m + plant["Z_wdot"], plant["Z_wdot"], 0.0, plant["K_lw"], plant["K_qw"]),
            # (19): 2 I_xx phi'' ... ; restoring m g BG.
            "roll": AxisModel("roll", 2 * plant["Ixx"], plant["Ixx"], bg_w, plant["K_lp"], plant["K_qp"]),
            # (17): 2 I_yy theta'' ... ; restoring m g BG.
            "pitch": AxisModel("pitch", 2 * plant["Iyy"], plant["Iyy"], bg_w, plant["K_lq"], plant["K_qq"]),
            # (20): 2 I_zz psi'' ... - tau_cable; tau_cable unknown to the controller: no stiffness.
            "yaw": AxisModel("yaw", 2 * plant["Izz"], plant["Izz"], 0.0, plant["K_lr"], plant["K_qr"]),
        }
    except KeyError as exc:
        raise ValueError(f"robot parameters: [plant] lacks {exc.args[0]!r}, needed by the controller's model") from None


def closed_loop(gains: Gains, model: AxisModel, *, acceleration_feedback: bool = True,
                unmodelled_stiffness: float = 0.0) -> tuple[float, float]:
    """(omega_n in rad/s, zeta) of the linear closed loop, with or without the K_m term.

    Without acceleration feedback the same K_p, K_v act on the bare inertia m:
    omega_n' = omega_n sqrt((m + K_m)/m), zeta' = zeta sqrt((m + K_m)/m).
    ``unmodelled_stiffness`` (N/m or N m/rad) is a restoring stiffness the plant has and the
    controller's model lacks (the tether's ``tether_k`` for yaw): it stiffens the loop and, as
    the feedforward k does not know it, leaves the DC gain K_p/(K_p + it) below one.
    """
    m_eff = model.inertia + (gains.K_m if acceleration_feedback else 0.0)
    stiffness = gains.K_p + model.stiffness + unmodelled_stiffness
    omega_n = math.sqrt(stiffness / m_eff)
    zeta = (gains.K_v + model.linear_damping) / (2.0 * math.sqrt(stiffness * m_eff))
    return omega_n, zeta


def step_overshoot(zeta: float) -> float:
    """Fractional overshoot of a second-order step response: exp(-pi zeta / sqrt(1 - zeta^2))."""
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2)) if zeta < 1.0 else 0.0


def settling_time(omega_n: float, zeta: float) -> float:
    """Approximate 2 % settling time (s): 4 / (zeta omega_n)."""
    return 4.0 / (zeta * omega_n)


def _require_positive(**values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise ValueError(f"Algorithm 1: {name}={value!r}; expected a finite number > 0")
