"""The pilot alone: his script against a stand-in for the robot under its controller (no FMU, no bus).

For the pilot's tests and for planning a scenario's timeline (how many tries a seed takes,
when the grasp and the release come) in a fraction of a second: the depth follows the sent
reference as a second-order loop of the given (omega_n, zeta); roll, pitch and yaw follow
theirs with first-order lags; the horizontal motion is the drone-style one the pilot
flies by: the force a tilt buys (:func:`bench.pilot.planar.planar_effectiveness`) against
the robot's mass, added mass and damping of bench/udrobot.toml, in {b}.  The gripper and
the capture are the bench's own (:class:`GripperModel`, :class:`GraspObject`).  This is
not the plant: every step response, coupling, delay and disturbance of the FMU is left
out, so a dry run says what the pilot does, not what the robot's errors are.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import params as robot_params
from ..canbus.attitude import body_to_ned_matrix
from ..devices.gripper import GripperModel
from ..pool.object import GraspObject
from ..scenario.loader import Scenario
from .base import View
from .planar import planar_effectiveness
from .scripted import ScriptedPilot

ATTITUDE_TAU_S = 0.3     # roll and pitch follow their references with this lag (s): the 4 rad/s loops
YAW_TAU_S = 1.0          # yaw lag (s): the 1.5 rad/s loop


@dataclass
class Rehearsal:
    """What the pilot did: phases (t, name), grasp and release times (s), tries, his re-commands."""

    tries: int = 0
    grasp_s: float | None = None
    release_s: float | None = None
    search_s: float | None = None
    sonar_fixes: int = 0
    phases: list[tuple[float, str]] = field(default_factory=list)
    recommands: list[tuple[float, str, float]] = field(default_factory=list)
    time_s: list[float] = field(default_factory=list)
    depth_m: list[float] = field(default_factory=list)
    ref_depth_m: list[float] = field(default_factory=list)
    stages: list[int] = field(default_factory=list)

    def phase_times(self, name: str) -> list[float]:
        return [t for t, n in self.phases if n == name]


def rehearse(scenario: Scenario, depth_omega_n: float, depth_zeta: float, *, h: float = 0.05,
             duration_s: float | None = None, record: bool = False) -> Rehearsal:
    """Fly ``scenario``'s pilot for ``duration_s`` (default the scenario's) in steps of ``h`` s against
    a depth loop of natural frequency ``depth_omega_n`` (rad/s) and damping ``depth_zeta``."""
    robot = robot_params.load()
    plant = {**robot.values("plant"), **scenario.plant}
    obj = GraspObject(scenario.object, plant["floor_depth"], plant["rho"], plant["g"])
    gripper = GripperModel(robot.values("gripper"))
    gripper_b = (plant["gripper_x"], plant["gripper_y"], plant["gripper_z"])
    effectiveness = planar_effectiveness(plant, obj)
    pilot = ScriptedPilot(scenario, gripper_b[2], effectiveness, gripper.actuation_time_s)
    mass = (plant["m"] + plant["X_udot"], plant["m"] + plant["Y_vdot"])
    linear, quadratic = (plant["K_lu"], plant["K_lv"]), (plant["K_qu"], plant["K_qv"])
    st = scenario.start
    x, y, z, w = st.x_m, st.y_m, st.depth_m, 0.0
    u = [0.0, 0.0]                       # body-frame horizontal velocity (m/s)
    phi = theta = 0.0
    psi = st.yaw_rad
    out = Rehearsal()
    last_phase = None
    steps = int(round((duration_s if duration_s is not None else scenario.info.duration_s) / h))
    for k in range(steps):
        t = k * h
        R = body_to_ned_matrix(phi, theta, psi)
        g = [x + sum(R[0][j] * gripper_b[j] for j in range(3)), y + sum(R[1][j] * gripper_b[j] for j in range(3)),
             z + sum(R[2][j] * gripper_b[j] for j in range(3))]
        sp = pilot.update(View(t, x, y, z, psi, phi, theta, g[0], g[1], gripper.position, obj.held))
        if pilot.phase.name != last_phase:
            last_phase = pilot.phase.name
            out.phases.append((t, last_phase))
        if record:
            out.time_s.append(t)
            out.depth_m.append(z)
            out.ref_depth_m.append(sp.depth_m)
            out.stages.append(pilot.stage)
        gripper.grip() if sp.gripper_close else gripper.release()
        gripper.step(t, h)
        if gripper.closed and not obj.held:
            if obj.try_capture(g, gripper_b, (phi, theta, psi)) and out.grasp_s is None:
                out.grasp_s = t
        elif obj.held and gripper.open_enough:
            obj.release()
            out.release_s = t
        # the stand-in closed loop over [t, t + h]
        a = depth_omega_n**2 * (sp.depth_m - z) - 2.0 * depth_zeta * depth_omega_n * w
        w += a * h
        z += w * h
        phi += (sp.roll_rad - phi) * h / ATTITUDE_TAU_S
        theta += (sp.pitch_rad - theta) * h / ATTITUDE_TAU_S
        psi += math.remainder(sp.yaw_rad - psi, 2 * math.pi) * h / YAW_TAU_S
        g_pitch, g_roll = effectiveness(obj.held)
        force = (g_pitch * theta, g_roll * phi)
        for i in range(2):
            u[i] += (force[i] - linear[i] * u[i] - quadratic[i] * abs(u[i]) * u[i]) / mass[i] * h
        c, s = math.cos(psi), math.sin(psi)
        x += (c * u[0] - s * u[1]) * h
        y += (s * u[0] + c * u[1]) * h
        obj.update(h, (x, y, z), (phi, theta, psi))
    out.tries = pilot.tries_at_capture
    out.search_s = pilot.search_s
    out.sonar_fixes = pilot.eyes.fixes
    out.recommands = list(pilot.stick.recommands)
    return out
