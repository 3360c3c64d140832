"""The log pilot: the setpoints of a recorded run, replayed at their recorded times (``[pilot] kind = "log"``).

What a pilot at the pool sent (udrobot.PilotSetpoint: depth, roll, pitch and yaw references and
the gripper request) is sent again at the same simulated times, each held until the next, with the
controller in the loop: the bench flies the run the pilot flew, and what differs is the robot.
The stages (and grasp tries) are the log's, so that the bench's metrics count the same windows.
Before the first recorded setpoint: the start depth, level, the start yaw, gripper open.

The recording is a CAN log (read by :mod:`bench.recorded`, ``[pilot].nodes`` mapping its node ids:
each udrobot.PilotSetpoint at its time, as the controller got it) or a telemetry.csv of a bench run
(its reference columns at every step).
"""
from __future__ import annotations

import bisect
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import BadInput
from ..scenario.loader import Scenario
from ..telemetry import Telemetry
from .base import Setpoint, View

#: The recorded columns the pilot replays, in the order of :class:`Setpoint`, and the stage.
REFERENCES = ("ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad", "gripper_cmd")
#: The same, as the fields of a log's udrobot.PilotSetpoint series (bench.recorded).
SETPOINT_FIELDS = ("depth_m", "roll_rad", "pitch_rad", "yaw_rad", "gripper")
EPS_S = 1e-6          # a setpoint recorded at t is due at a step at t (the log's times are rounded)


def is_telemetry_csv(path: Path) -> bool:
    """True for a telemetry.csv (its header begins with time_s), not a CAN log in python-can's CSV."""
    if path.suffix != ".csv":
        return False
    with open(path, encoding="utf-8", errors="replace") as f:
        return f.readline().split(",", 1)[0].strip() == "time_s"


class LogPilot:
    """``update(view)`` returns the recorded setpoint at ``view.t``: the last one at or before it; the stage and
    the try number are the recording's at ``view.t``.

    ``setpoints``: ``(times_s, rows)``, each row (depth m, roll rad, pitch rad, yaw rad, gripper 0/1) as sent;
    ``stages``: ``(times_s, stage, try)``.
    """

    def __init__(self, scenario: Scenario, setpoints: tuple[Sequence[float], Sequence[tuple]],
                 stages: tuple[Sequence[float], Sequence[int], Sequence[int]], source: str = "the recording"):
        self.times, self.rows = [float(t) for t in setpoints[0]], [tuple(map(float, r)) for r in setpoints[1]]
        self.stage_times, self.stages, self.tries = ([float(t) for t in stages[0]], [int(s) for s in stages[1]],
                                                     [int(n) for n in stages[2]])
        if not self.times or not self.stage_times:
            raise BadInput(f"{source}: expected the pilot's setpoints and the stages of the run (none recorded)")
        self.before = (scenario.start.depth_m, 0.0, 0.0, scenario.start.yaw_rad, 0.0)
        after = scenario.info.end_when_done_s
        end = max(self.times[-1], self.stage_times[-1])
        #: the procedure is over when the log ends, less the time the scenario runs on after it
        self.done_at_s = max(end - after, 0.0) if after is not None else None
        self.stage = 0
        self.try_number = 0
        self.tries_at_capture = 0
        self._t = -math.inf

    @classmethod
    def from_telemetry(cls, scenario: Scenario, recorded: Telemetry) -> "LogPilot":
        """From a telemetry.csv: its reference columns at every row."""
        missing = [c for c in (*REFERENCES, "stage") if c not in recorded]
        if missing:
            raise BadInput(f"{recorded.source}: expected the pilot's setpoints and the stages of the run "
                           f"(missing: {', '.join(missing)})")
        t = recorded.time_s
        tries = recorded["try"] if "try" in recorded else np.zeros(len(t))
        return cls(scenario, (t, list(zip(*(recorded[c] for c in REFERENCES)))), (t, recorded.stage, tries),
                   recorded.source)

    @classmethod
    def from_run(cls, scenario: Scenario, run) -> "LogPilot":
        """From a CAN log read back (:class:`bench.recorded.RecordedRun`): each udrobot.PilotSetpoint at its time,
        the stages found on the AHRS sample times."""
        sp, t = run.series["setpoint"], run.telemetry
        return cls(scenario, (sp.time_s, list(zip(*(sp[f] for f in SETPOINT_FIELDS)))),
                   (t.time_s, t.stage, t["try"]), str(run.source))

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> "LogPilot":
        """The pilot of ``[pilot] log`` (and ``nodes``), relative to the scenario file."""
        folder = scenario.path.parent
        path = folder / scenario.pilot.log
        if is_telemetry_csv(path):
            return cls.from_telemetry(scenario, Telemetry.load(path))
        from ..recorded import NodeMap, read_log

        nodes = NodeMap.load(folder / scenario.pilot.nodes) if scenario.pilot.nodes else None
        run = read_log(path, nodes=nodes, plant=dict(scenario.plant), carry_depths=len(scenario.pilot.carry_depths_m))
        return cls.from_run(scenario, run)

    @property
    def finished_at_s(self) -> float | None:
        """When the recorded procedure was over (the scenario's ``end_when_done_s`` before the log ends)."""
        return self.done_at_s if self.done_at_s is not None and self._t >= self.done_at_s else None

    def update(self, v: View) -> Setpoint:
        self._t = v.t
        i = bisect.bisect_right(self.times, v.t + EPS_S) - 1
        row = self.rows[i] if i >= 0 else self.before
        k = bisect.bisect_right(self.stage_times, v.t + EPS_S) - 1
        if k >= 0:
            self.stage, self.try_number = self.stages[k], self.tries[k]
        if v.holding and not self.tries_at_capture:
            self.tries_at_capture = self.try_number
        depth, roll, pitch, yaw, gripper = (b if math.isnan(r) else r for r, b in zip(row, self.before))
        return Setpoint(depth, roll, pitch, yaw, gripper > 0.5)
