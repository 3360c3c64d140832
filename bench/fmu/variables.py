"""Names of the plant FMU's variables that the bench relies on, and the payload they carry.

The FMU itself (fmus/UDrobot/modelDescription.xml and config.h) is the definition;
this module names what the bench reads and writes, in a fixed order.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Output variables of the plant, in the order of ``PlantOutputs.values``.
OUTPUTS: tuple[str, ...] = (
    "x", "y", "z", "phi", "theta", "psi",            # eta (m, rad), NED, z = depth
    "u", "v", "w", "p", "q", "r",                    # nu (m/s, rad/s), {b}
    "du", "dv", "dw", "dp", "dq", "dr",              # nu' (m/s2, rad/s2)
    "f_x", "f_y", "f_z",                             # specific force at the body origin, {b} (m/s2)
    "depth", "pressure",                             # depth sensor port (m, Pa absolute)
    "thrust1", "thrust2", "thrust3", "thrust4",      # N, thrusters = columns of B(alpha) (15)
    "gripper_x", "gripper_y", "gripper_z",           # grasp point in {i} (m)
    "contact",                                       # 1.0 while the skids touch the floor, else 0.0
)
INDEX: dict[str, int] = {name: i for i, name in enumerate(OUTPUTS)}

ROTORS: tuple[str, ...] = ("n1", "n2", "n3", "n4")   # signed rotor speeds, rpm
PAYLOAD: tuple[str, ...] = ("payload_m", "payload_V", "payload_x", "payload_y", "payload_z",
                            "payload_ma", "payload_Kq")
#: External disturbance inputs: a force in {n} at the body origin (N), a moment in {b} (N m).
#: Optional: a plant FMU without them runs, and a disturbance it is asked for is an error.
DISTURBANCE: tuple[str, ...] = ("F_ext_x", "F_ext_y", "F_ext_z", "M_ext_x", "M_ext_y", "M_ext_z")
INPUTS: tuple[str, ...] = ROTORS + PAYLOAD

#: The FMU parameter that sets each component of the initial eta.
START: dict[str, str] = {"x": "x0", "y": "y0", "z": "z0", "phi": "phi0", "theta": "theta0", "psi": "psi0"}
EXTRA_PARAMETERS: tuple[str, ...] = ("h_int",) + tuple(START.values())

#: What an FMU must have for the bench to use it as the plant.
REQUIRED: tuple[str, ...] = OUTPUTS + INPUTS + EXTRA_PARAMETERS


def fmu_parameter_name(key: str) -> str:
    """The FMU parameter of a bench/udrobot.toml [plant] key: the same name, with "_b"
    (in the body frame) appended where the key is also an output (gripper_x/y/z)."""
    return f"{key}_b" if key in INDEX else key


@dataclass(frozen=True)
class Payload:
    """An object held at the gripper, as the FMU's payload inputs take it."""

    mass_kg: float
    volume_m3: float
    position_b_m: tuple[float, float, float]   # in {b}
    added_mass_kg: float = 0.0                 # isotropic translational added mass, kg
    drag_Kq: float = 0.0                       # isotropic quadratic drag, N s2/m2

    def values(self) -> tuple[float, ...]:
        """The payload inputs in the order of ``PAYLOAD``."""
        x, y, z = self.position_b_m
        return (float(self.mass_kg), float(self.volume_m3), float(x), float(y), float(z),
                float(self.added_mass_kg), float(self.drag_Kq))


NO_PAYLOAD: tuple[float, ...] = (0.0,) * len(PAYLOAD)
