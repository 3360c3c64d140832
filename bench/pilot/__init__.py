"""The pilot: who flies the robot through the scenario, as the pool-side pilot of the paper did (Section 5.1).

:class:`~bench.pilot.base.Pilot` is what the master calls each step (``update(view) -> Setpoint``
and the ``stage``, ``try_number``, ``tries_at_capture``, ``finished_at_s`` it records);
:func:`make_pilot` builds the one of ``[pilot].kind``:

* :mod:`bench.pilot.scripted`: the grasp procedure, with its depth stick (:mod:`bench.pilot.stick`)
  and its eyes, the camera and the sonar (:mod:`bench.pilot.search`);
* :mod:`bench.pilot.profile`: reference steps or ramps from ``[profile]``;
* :mod:`bench.pilot.log`: the setpoints of a recorded run at their recorded times (``[pilot].log``).

:mod:`bench.pilot.planar` is what the pilot knows of drone-style planar motion, and
:mod:`bench.pilot.dryrun` flies the scripted pilot against a stand-in closed loop (no FMU, no bus).
"""
from __future__ import annotations

from typing import Callable

from ..scenario.loader import Scenario
from .base import Pilot, Setpoint, View
from .log import LogPilot
from .profile import ProfilePilot
from .scripted import ScriptedPilot

__all__ = ["Pilot", "Setpoint", "View", "make_pilot"]


def make_pilot(scenario: Scenario, gripper_z_m: float, planar_effectiveness: Callable[[bool], tuple[float, float]],
               gripper_time_s: float) -> Pilot:
    """The pilot of ``[pilot].kind``: the grasp procedure (ScriptedPilot), a profile or a recorded run's
    setpoints.  The grasp pilot draws from random streams of its own, derived from the scenario's seed."""
    if scenario.pilot.kind in PILOTS:
        return PILOTS[scenario.pilot.kind](scenario)
    return ScriptedPilot(scenario, gripper_z_m, planar_effectiveness, gripper_time_s)


#: The pilots that fly from the scenario alone, by ``[pilot].kind`` (the grasp pilot needs the robot too).
PILOTS: dict[str, Callable[[Scenario], Pilot]] = {"profile": ProfilePilot, "log": LogPilot.for_scenario}
