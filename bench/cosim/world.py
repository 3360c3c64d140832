"""The world around the robot over one step: the gripper meets the object, catches it or lets it go.

:meth:`World.step` decides, from the plant outputs y(t_k), whether the closed gripper caught
the object (:meth:`bench.pool.object.GraspObject.try_capture`) or the opened one let it go;
either way the pool's models learn of it (``[pool.mass]``, ``[pool.swing]``, ``[pool.jets]``),
the gripper feels the held weight, the FMU gets the new payload and the run's log an event.
Then the object moves with the robot or settles toward the floor.
"""
from __future__ import annotations

from typing import Sequence

from ..events import EventLog
from ..fmu import INDEX, Plant
from ..pilot import Pilot
from ..pool import Environment
from ..pool.object import GraspObject

I_X, I_Y, I_Z, I_PHI, I_THETA, I_PSI = (INDEX[n] for n in ("x", "y", "z", "phi", "theta", "psi"))
I_GX, I_GY, I_GZ = INDEX["gripper_x"], INDEX["gripper_y"], INDEX["gripper_z"]


class World:
    """The object, the gripper that reaches for it and the pool models that hold it, for one run."""

    def __init__(self, obj: GraspObject, gripper, gripper_b: tuple[float, float, float], pool: Environment,
                 plant: Plant, pilot: Pilot, events: EventLog, h_s: float):
        self.obj, self.gripper, self.gripper_b, self.pool = obj, gripper, gripper_b, pool
        self.plant, self.pilot, self.events, self.h_s = plant, pilot, events, h_s

    def step(self, t: float, y: Sequence[float]) -> None:
        """Grasp or release at ``t`` from y(t) (eta_1 m, eta_2 rad, the gripper's position in {n}); then
        the object over [t, t + h]."""
        obj, gripper, pool = self.obj, self.gripper, self.pool
        eta_2 = (y[I_PHI], y[I_THETA], y[I_PSI])
        held_before = obj.held
        if gripper.closed and not obj.held:
            if obj.try_capture((y[I_GX], y[I_GY], y[I_GZ]), self.gripper_b, eta_2):
                self.events.add(t, "grasp", f"try {self.pilot.try_number}")
                gripper.held_weight_N = obj.net_weight_N
                pool.hold(obj, y)
        elif obj.held and gripper.open_enough:
            obj.release()
            pool.release()
            gripper.held_weight_N = 0.0
            self.events.add(t, "release", f"at x={y[I_X]:.2f} y={y[I_Y]:.2f}")
        if obj.held != held_before:
            self.plant.set_payload(obj.payload())
        obj.update(self.h_s, (y[I_X], y[I_Y], y[I_Z]), eta_2)
