"""``[pool.mass]``: the leftward centre of mass of the paper's Sec. 7.2.

"The centre of mass is moved leftward and there is a load torque": the negative roll offset
seen after every grasp.  Two offsets, both through the FMU's own inputs:

- the robot's centre of mass: [plant].r_com_x/y plus the offsets, as FMU parameters at
  set-up (so the restoring moment of (12)-(14) sees it; the controller does not);
- the held object: its position in {b} moved by ``payload_y_m`` across the fingers when it
  is caught (the FMU's payload, eq. (5)-(6) with the payload's mass at r_pay), so its net
  weight (m - rho V) g gives a roll moment; the recorded object position moves with it.

And the robot's trim: ``buoyancy_N`` of floats (or ballast) at the centre of buoyancy, as the
FMU parameter [plant].volume plus buoyancy_N / (rho g), so B - W of (12) grows by it.  The
controller's model keeps the robot's file values and has no gravity compensation (Sec. 7.1:
"the absence of gravity compensation could be one of the error source"), so depth settles
(B - W) / K_p above its reference.
"""
from __future__ import annotations

from typing import Mapping

from ..scenario.pool.water import Mass


class MassModel:
    """The offsets of one run: :meth:`plant_parameters` at set-up, :meth:`hold` at each capture."""

    name = "mass"

    def __init__(self, spec: Mass):
        self.spec = spec

    def plant_parameters(self, plant: Mapping[str, float]) -> dict[str, float]:
        """The FMU parameters r_com_x, r_com_y (m) with the offsets added to the run's values, and the
        volume (m3) with the trim's."""
        s = self.spec
        return {"r_com_x": plant["r_com_x"] + s.com_x_m, "r_com_y": plant["r_com_y"] + s.com_y_m,
                "volume": plant["volume"] + s.buoyancy_N / (plant["rho"] * plant["g"])}

    def hold(self, obj) -> None:
        """The object just caught (:class:`bench.pool.object.GraspObject`) sits ``payload_y_m`` across
        the fingers: its position in {b} (what becomes the FMU's payload) moves by that in y."""
        x, y, z = obj.offset_b
        obj.offset_b = (x, y + self.spec.payload_y_m, z)
