"""The pool's physics acting on the robot: the runtime of the ``[pool.*]`` models of :mod:`bench.scenario.pool`.

:class:`Environment` is built once per run from the scenario, the run's plant values and the
``[esc]`` values; the master (:mod:`bench.cosim.master`) calls, over each step [t_k, t_k+1]:

1. :meth:`Environment.supply` before the ESCs step (``[pool.power]``: the supply voltage);
2. :meth:`Environment.hold` / :meth:`Environment.release` when the object is caught or let go
   (``[pool.mass]``: where it sits; ``[pool.swing]``: its pendulum; ``[pool.jets]``: the thrusters'
   jets on it);
3. :meth:`Environment.step` with y(t_k) before the FMU steps: the sum of the force models'
   (F_n, M_b) (a force in {n} at the body origin, N; a moment in {b}, N m), held over the
   step through the FMU inputs F_ext / M_ext (``plant.set_disturbance``).

A model that is off is not built: it costs nothing and draws nothing.  Each model's noise
comes from its own generator (:func:`bench.pool.noise.stream`), never the run's, so a model
switched on or off never shifts the draws of the run's own generator.  Equations and
sources: ``docs/pool.md``.
"""
from __future__ import annotations

from typing import Mapping, Sequence

from ..scenario.loader import Scenario
from .current import CurrentModel
from .frames import Motion
from .jets import JetsModel
from .mass import MassModel
from .power import Supply
from .swing import StemModel, SwingModel
from .tether import TetherModel
from .walls import WallsModel
from .waves import WavesModel

__all__ = ["Environment"]

#: [pool.swing].hold -> the model of the held object's swing
HOLDS = {"rope": SwingModel, "stem": StemModel}


class Environment:
    """The pool models of one run (see the module docstring)."""

    def __init__(self, scenario: Scenario, plant: Mapping[str, float], esc: Mapping[str, float]):
        pool, seed, h = scenario.pool, scenario.info.seed, scenario.info.step_s
        self.mass = MassModel(spec) if (spec := pool.get("mass")) else None
        self.swing = HOLDS[spec.hold](spec, scenario.object, plant, h) if (spec := pool.get("swing")) else None
        builders = (("tether", TetherModel), ("current", CurrentModel), ("waves", WavesModel), ("walls", WallsModel))
        self.forces = [cls(spec, plant, seed, h) for name, cls in builders if (spec := pool.get(name))]
        self.walls = next((m for m in self.forces if isinstance(m, WallsModel)), None)
        swinging = self.swing if self.swing is not None and self.swing.swings else None
        self.jets = JetsModel(spec, scenario.object, plant, swinging) if (spec := pool.get("jets")) else None
        if self.jets is not None and self.jets.acts:
            self.forces.append(self.jets)       # before the swing advances: where the object is at t_k
        if swinging is not None:
            self.forces.append(swinging)
        #: True when a model applies a force or a moment (the master then sets the FMU's disturbance)
        self.acting = bool(self.forces)
        self._power = pool.get("power")
        self._esc = esc
        self.power: Supply | None = None
        self.nominal_V = esc["voltage"]
        self.load = [0.0] * 6                  # F_n (N), M_b (N m) of the last step

    # ---------------------------------------------------------------- set-up
    def plant_parameters(self, plant: Mapping[str, float]) -> dict[str, float]:
        """FMU parameters the models change ([pool.mass]: the centre of mass), from the run's values."""
        return self.mass.plant_parameters(plant) if self.mass is not None else {}

    def attach(self, rotors: Sequence) -> None:
        """The restbus's rotors (emulated ESCs get the supply of [pool.power])."""
        if self._power is not None:
            self.power = Supply(self._power, self._esc, rotors)

    # ---------------------------------------------------------------- each step
    def supply(self, t: float, h: float) -> None:
        """Before the ESCs step over [t, t + h]: the supply voltage ([pool.power])."""
        if self.power is not None:
            self.power.apply(t, h)

    def hold(self, obj, y: Sequence[float]) -> None:
        """The object was just caught (before its payload goes to the FMU)."""
        if self.mass is not None:
            self.mass.hold(obj)
        if self.swing is not None:
            self.swing.hold(obj, Motion(y))
        if self.jets is not None:
            self.jets.hold(obj)

    def release(self) -> None:
        if self.swing is not None:
            self.swing.release()
        if self.jets is not None:
            self.jets.release()


    def step(self, t: float, h: float, y: Sequence[float]) -> tuple[tuple[float, float, float],
                                                                    tuple[float, float, float]]:
        """(F_n, M_b) over [t, t + h] from y(t): the sum of every force model."""
        acc = [0.0] * 6
        m = Motion(y)
        for model in self.forces:
            model.add(t, h, m, acc)
        self.load = acc
        return (acc[0], acc[1], acc[2]), (acc[3], acc[4], acc[5])

    # ---------------------------------------------------------------- records
    @property
    def telemetry(self) -> list[float]:
        """F_n (N), M_b (N m) of the last step and the supply voltage (V): the telemetry columns
        ``bench.cosim.recorder.POOL_COLUMNS``."""
        return [*self.load, self.power.voltage_V if self.power is not None else self.nominal_V]

    def counters(self) -> dict[str, float]:
        """What summary.json's ``counters.pool`` records of the run: the supply's ([pool.power]) and the
        time against a wall ([pool.walls])."""
        out = self.power.counters() if self.power is not None else {}
        if self.walls is not None:
            out["wall_contact_s"] = round(self.walls.contact_s, 3)
        return out
