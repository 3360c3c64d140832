"""``[pool.*]`` models that act on the hull, the payload and the power: forces, torques, mass, voltage.

Runtime: :mod:`bench.pool`; equations and sources: ``docs/pool.md``.  Every parameter's name
ends in its unit (or is a plain number, unit "1").  The defaults are first guesses of the
right order (the level of each model is calibrated against the paper's Section 6 later),
so a scenario may declare a model with its ``source`` alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from ..schema import rule
from .base import PoolModel


@dataclass(frozen=True, kw_only=True)
class Tether(PoolModel):
    """The two cables from the surface (power and data, Sec. 2): a yaw twist torque, eq. (20)'s
    tau_cable, and their wet weight and drag pulling at the attachment point."""

    twist_bias_Nm: float = field(default=0.0, metadata=rule(float, "N.m", doc=(
        "constant yaw torque of the cables about the vertical (on top of [plant].tether_bias, which the FMU "
        "applies in every profile)")))
    twist_std_Nm: float = field(default=0.02, metadata=rule(float, "N.m", minimum=0.0, doc=(
        "standard deviation of the slowly varying twist torque (a Gauss-Markov process)")))
    twist_time_s: float = field(default=30.0, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True, doc=(
        "correlation time of the twist torque (assumed: tens of seconds)")))
    attach_b_m: tuple[float, float, float] = field(default=(0.0, 0.0, -0.10), metadata=rule(
        "vector", "m", length=3, doc="where the cables leave the robot, in {b} (z up is negative: the top)"))
    lines: int = field(default=2, metadata=rule(int, "1", minimum=1, maximum=10, doc="cables (paper: two)"))
    diameter_m: float = field(default=0.008, metadata=rule(float, "m", minimum=0.0, doc="diameter of one cable"))
    wet_weight_N_per_m: float = field(default=0.02, metadata=rule(float, "N/m", doc=(
        "weight in water of one metre of one cable (negative: it floats); 0.02: near-neutral cables")))
    drag_coefficient: float = field(default=1.2, metadata=rule(float, "1", minimum=0.0, doc=(
        "Cd of a cable across the flow (a cylinder at Re 1e3-1e4)")))
    slack_m: float = field(default=1.0, metadata=rule(float, "m", minimum=0.0, doc=(
        "cable in the water beyond the attachment's depth: the length in water is depth + slack")))


@dataclass(frozen=True, kw_only=True)
class Current(PoolModel):
    """Low-frequency forces in {n} from the pool's recirculation, and the robot's own thruster wash
    reflected by the floor and the walls (growing near them)."""

    north_std_N: float = field(default=0.02, metadata=rule(float, "N", minimum=0.0, doc=(
        "standard deviation of the recirculation force along {n} x (the pool's 4 m length); 0.02 N is the "
        "robot's drag in a drift of about 1 cm/s")))
    east_std_N: float = field(default=0.01, metadata=rule(float, "N", minimum=0.0, doc="along {n} y (2 m width)"))
    down_std_N: float = field(default=0.05, metadata=rule(float, "N", minimum=0.0, doc="along {n} z (heave)"))
    time_s: float = field(default=20.0, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True, doc=(
        "correlation time of the recirculation")))
    wash_fraction: float = field(default=0.02, metadata=rule(float, "1", minimum=0.0, maximum=1.0, doc=(
        "standard deviation of the reflected wash as a fraction of the summed thrust magnitudes, at a wall "
        "or the floor")))
    wash_length_m: float = field(default=0.25, metadata=rule(float, "m", minimum=0.0, exclusive_minimum=True,
                                                             doc="e-folding distance of the wash from a wall"))
    wash_time_s: float = field(default=1.0, metadata=rule(float, "s", minimum=0.0, exclusive_minimum=True, doc=(
        "correlation time of the wash (eddies of the jets)")))


@dataclass(frozen=True, kw_only=True)
class Waves(PoolModel):
    """Small surface waves (the pool's chop): heave and surge force and a pitch/roll moment, decaying
    with depth as exp(-k z), deep-water dispersion k = omega^2 / g."""

    height_m: float = field(default=0.01, metadata=rule(float, "m", minimum=0.0, doc="crest to trough"))
    period_s: float = field(default=1.0, metadata=rule(float, "s", minimum=0.1, maximum=30.0))
    direction_rad: float = field(default=0.0, metadata=rule(float, "rad", minimum=-math.pi, maximum=math.pi,
                                                            doc="where the waves go, from {n} x toward y"))
    shape_m2: float = field(default=0.01, metadata=rule(float, "m2", doc=(
        "mean squared horizontal minus vertical extent of the displaced volume about its centre "
        "(0.01 for a 0.4 x 0.4 x 0.2 m hull; 0 for a sphere): the arm of the wave moment")))


@dataclass(frozen=True, kw_only=True)
class Mass(PoolModel):
    """The leftward centre of mass of Sec. 7.2 ("the centre of mass is moved leftward and there is a
    load torque"): an offset of the robot's own, and the held object left of the fingers' centre;
    and the robot's trim of the day (its net buoyancy, which the controller does not compensate)."""

    com_x_m: float = field(default=0.0, metadata=rule(float, "m", minimum=-0.05, maximum=0.05, doc=(
        "added to [plant].r_com_x")))
    com_y_m: float = field(default=0.0, metadata=rule(float, "m", minimum=-0.05, maximum=0.05, doc=(
        "added to [plant].r_com_y ({b} y is starboard: leftward is negative); 0: the offset comes with the "
        "grasp, as Sec. 7.2 sees it")))
    buoyancy_N: float = field(default=0.0, metadata=rule(float, "N", minimum=-20.0, maximum=20.0, doc=(
        "net buoyancy added to the robot's own (floats, positive, or ballast, negative, as it was trimmed for "
        "the test) at the centre of buoyancy: [plant].volume grows by buoyancy_N / (rho g); the controller "
        "does not know it (no gravity compensation, Sec. 7.1)")))
    payload_y_m: float = field(default=-0.02, metadata=rule(float, "m", minimum=-0.2, maximum=0.2, doc=(
        "where the held object sits across the fingers, in {b} y (negative: left of their centre)")))


HOLDS = ("rope", "stem")


@dataclass(frozen=True, kw_only=True)
class Swing(PoolModel):
    """An object hanging below the fingers ([object].hang_m > 0: the bottle's rope, the plant's stem) swings
    about the grasp point instead of being held rigidly: on a rope as a damped spherical pendulum, clamped
    at a stem as a planar one across the robot."""

    damping_ratio: float = field(default=0.02, metadata=rule(float, "1", minimum=0.0, maximum=2.0, doc=(
        "linear damping of the swing (the rope, the fingers), on top of the object's own drag "
        "[object].drag_Kq")))
    hold: str = field(default="rope", metadata=rule(str, choices=HOLDS, doc=(
        "how the fingers hold the object: rope (it turns freely about the grasp point, a spherical pendulum); "
        "stem (fingers closing along {b} x clamp it: it turns only about {b} x, a pendulum across the robot, "
        "and moves with the robot in pitch and yaw)")))


@dataclass(frozen=True, kw_only=True)
class Jets(PoolModel):
    """The thrusters' jets on the held object: where the object ([object].width_m across) lies under a
    thruster that pushes the robot up, its jet crosses the object, which takes a share of the jet's
    momentum; held by the gripper, it gives that share back to the robot, which loses it from that
    thruster's thrust (the thrust deduction of a hull in a propeller's slipstream)."""

    absorbed_fraction: float = field(default=0.5, metadata=rule(float, "1", minimum=0.0, maximum=1.0, doc=(
        "share of the momentum of the jet that crosses the object which the object takes (a porous canopy of "
        "leaves: assumed)")))
    jet_radius_m: float = field(default=0.06, metadata=rule(float, "m", minimum=0.0, exclusive_minimum=True, doc=(
        "radius of a jet where it meets the object (the T200's 76 mm propeller, its jet spreading over the "
        "0.25 m down to the fingers: assumed)")))
    stem_moment_fraction: float = field(default=0.0, metadata=rule(float, "1", minimum=0.0, maximum=1.0, doc=(
        "with [pool.swing]: the share of the jets' moment about the fingers that the hold passes to the robot "
        "about the axes it clamps ([pool.swing].hold: a rope, none; a stem, {b} y and z): the leaves bend under "
        "the jets (0: none of it; 1: as a rigid disc)")))


@dataclass(frozen=True, kw_only=True)
class Power(PoolModel):
    """The supply through the power line: open-circuit voltage falling with the charge used,
    resistance times the current of the four ESCs, a current limit; the T200's speed falls with it."""

    full_V: float = field(default=16.0, metadata=rule(float, "V", minimum=1.0, maximum=60.0, doc=(
        "open-circuit voltage at full charge")))
    drop_V: float = field(default=3.0, metadata=rule(float, "V", minimum=0.0, maximum=60.0, doc=(
        "fall of the open-circuit voltage over the whole capacity (linear; then it stays at full_V - drop_V)")))
    capacity_Ah: float = field(default=18.0, metadata=rule(float, "A.h", minimum=0.0, exclusive_minimum=True))
    resistance_ohm: float = field(default=0.1, metadata=rule(float, "ohm", minimum=0.0, doc=(
        "internal resistance plus both conductors of the power line")))
    current_limit_A: float = field(default=60.0, metadata=rule(float, "A", minimum=0.0, exclusive_minimum=True, doc=(
        "the supply's (or fuse's) current limit: 60 A, the continuous rating of the Blue Robotics 14.8 V 18 Ah "
        "battery (bluerobotics.com/learn/battery-info) whose capacity is capacity_Ah's")))
    speed_exponent: float = field(default=0.6034, metadata=rule(float, "1", minimum=0.34, maximum=1.5, doc=(
        "rotor speed at a command goes as (V / [esc].voltage)^speed_exponent; 0.6034 puts the full-command "
        "thrust at 12 V at the T200 data's 3.71 of 5.25 kgf at 16 V")))


@dataclass(frozen=True, kw_only=True)
class Walls(PoolModel):
    """The pool's four walls (4 m x 2 m, Section 5) push back on the robot that reaches them: a soft
    spring-damper on its plan, a disc about the body origin (no moment, no friction)."""

    hull_radius_m: float = field(default=0.24, metadata=rule(float, "m", minimum=0.0, maximum=0.9, doc=(
        "radius of the robot's plan about the body origin: the thrusters at (+-x_bar, +-y_bar) of (15), "
        "0.19 m out, and their guards")))
    stiffness_N_per_m: float = field(default=200.0, metadata=rule(float, "N/m", minimum=0.0, exclusive_minimum=True,
                                                                  maximum=2000.0, doc=(
        "the wall's spring; soft, as the force is held over a step: omega h well under 1 for the robot's mass")))
    damping_N_s_per_m: float = field(default=85.0, metadata=rule(float, "N.s/m", minimum=0.0, maximum=1000.0, doc=(
        "the wall's damper (85: critical for 200 N/m and the 9 kg of the robot in surge); it pushes, never pulls")))


#: name -> declaration, for :data:`bench.scenario.pool.MODELS`
MODELS: Mapping[str, type[PoolModel]] = MappingProxyType({
    "tether": Tether, "current": Current, "waves": Waves, "mass": Mass, "swing": Swing, "jets": Jets,
    "power": Power, "walls": Walls})
