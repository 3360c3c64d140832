"""What the pilot knows of how the robot flies: the horizontal force a tilt buys (drone-style planar motion).

The scripted pilot (:mod:`bench.pilot.scripted`) turns the planar force it wants into roll
and pitch references through these gains; the dry run (:mod:`bench.pilot.dryrun`) moves its
stand-in robot with them.  Plant values by the names of bench/udrobot.toml ``[plant]``.
"""
from __future__ import annotations

import math
from typing import Mapping


def planar_effectiveness(plant: Mapping[str, float], obj):
    """What the pilot knows of drone-style planar motion: N of horizontal force per rad of tilt.

    A tilt turns the depth loop's thrust F_Z (which balances the net buoyancy
    B - W) into a horizontal force, F_Z sin(tilt); holding a pitch angle
    against the restoring moment W BG sin(theta) takes a pitch torque that the
    tilted thrusters (X row of eq. 15) pair with a surge force
    -tan(alpha)/x_bar times that torque.  Returns ``f(holding) -> (pitch, roll)``
    gains in {b}: force along x per rad of pitch, along y per rad of roll.
    """
    g, rho = plant["g"], plant["rho"]
    net_up = (rho * plant["volume"] - plant["m"]) * g            # B - W of the robot (N)
    w_bg = plant["m"] * g * (plant["r_com_z"] - plant["r_cob_z"])
    coupling = math.tan(plant["alpha"]) / plant["x_bar"]

    def gains(holding: bool) -> tuple[float, float]:
        up, wbg = net_up, w_bg
        if holding:
            up -= obj.net_weight_N
            wbg += obj.spec.mass_kg * g * (plant["gripper_z"] + obj.spec.hang_m)
        f_z = up                                                   # thrust down that holds the depth
        return f_z - coupling * wbg, -f_z

    return gains
