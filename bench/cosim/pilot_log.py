"""The log pilot: the setpoints of a recorded run, replayed at their recorded times (``[pilot] kind = "log"``).

What a pilot at the pool sent (udrobot.PilotSetpoint: depth, roll, pitch and yaw references and
the gripper request) is sent again at the same simulated times, each held until the next, with the
controller in the loop: the bench flies the run the pilot flew, and what differs is the robot.
The stages (and grasp tries) are the log's, so that the bench's metrics count the same windows.
Before the first recorded setpoint: the start depth, level, the start yaw, gripper open.

The recording is a CAN log (read by :mod:`bench.recorded`, ``[pilot].nodes`` mapping its node ids)
or a telemetry.csv (a run of the bench, or a log already read: ``bench compare`` reads the log once
and gives its runs the table).
"""
from __future__ import annotations

import bisect
import math
from pathlib import Path

from ..errors import BadInput
from ..report.telemetry import Telemetry
from ..scenario.loader import Scenario
from .pilot import Setpoint, View

#: The recorded columns the pilot replays, in the order of :class:`Setpoint`, and the stage.
REFERENCES = ("ref_depth_m", "ref_roll_rad", "ref_pitch_rad", "ref_yaw_rad", "gripper_cmd")
EPS_S = 1e-6          # a setpoint recorded at t is due at a step at t (the log's times are rounded)


def is_telemetry_csv(path: Path) -> bool:
    """True for a telemetry.csv (its header begins with time_s), not a CAN log in python-can's CSV."""
    if path.suffix != ".csv":
        return False
    with open(path, encoding="utf-8", errors="replace") as f:
        return f.readline().split(",", 1)[0].strip() == "time_s"


def read_recorded(path: str | Path, nodes: str | Path | None = None, carry_depths: int | None = None) -> Telemetry:
    """The recorded run at ``path`` as telemetry columns: a telemetry.csv as it is, a CAN log through
    :func:`bench.recorded.read_log` (``nodes``: a TOML of its roles' node ids; ``carry_depths``: how many
    depths the pilot held in stage 3, to find the stages)."""
    path = Path(path)
    if is_telemetry_csv(path):
        return Telemetry.load(path)
    from ..recorded import NodeMap, read_log

    node_map = NodeMap.load(nodes) if nodes is not None else None
    return read_log(path, nodes=node_map, carry_depths=carry_depths).telemetry


class LogPilot:
    """``update(view)`` returns the recorded setpoint at ``view.t``: the last one at or before it."""

    def __init__(self, scenario: Scenario, recorded: Telemetry):
        missing = [c for c in (*REFERENCES, "stage") if c not in recorded]
        if missing or len(recorded) == 0:
            raise BadInput(f"{recorded.source}: expected the pilot's setpoints and the stages of the run "
                           f"(missing: {', '.join(missing) or 'every row'})")
        self.times = [float(t) for t in recorded.time_s]
        self.rows = [tuple(float(v) for v in row) for row in zip(*(recorded[c] for c in REFERENCES))]
        self.stages = [int(s) for s in recorded.stage]
        self.tries = [int(n) for n in recorded["try"]] if "try" in recorded else [0] * len(self.times)
        self.before = (scenario.start.depth_m, 0.0, 0.0, scenario.start.yaw_rad, 0.0)
        after = scenario.info.end_when_done_s
        #: the procedure is over when the log ends, less the time the scenario runs on after it
        self.done_at_s = max(self.times[-1] - after, 0.0) if after is not None else None
        self.stage = 0
        self.try_number = 0
        self.tries_at_capture = 0
        self._t = -math.inf

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> "LogPilot":
        """The pilot of ``[pilot] log`` (and ``nodes``), relative to the scenario file."""
        folder = scenario.path.parent
        nodes = folder / scenario.pilot.nodes if scenario.pilot.nodes else None
        return cls(scenario, read_recorded(folder / scenario.pilot.log, nodes, len(scenario.pilot.carry_depths_m)))

    @property
    def finished_at_s(self) -> float | None:
        """When the recorded procedure was over (the scenario's ``end_when_done_s`` before the log ends)."""
        return self.done_at_s if self.done_at_s is not None and self._t >= self.done_at_s else None

    def update(self, v: View) -> Setpoint:
        self._t = v.t
        i = bisect.bisect_right(self.times, v.t + EPS_S) - 1
        row = self.rows[i] if i >= 0 else self.before
        if i >= 0:
            self.stage, self.try_number = self.stages[i], self.tries[i]
        if v.holding and not self.tries_at_capture:
            self.tries_at_capture = self.try_number
        depth, roll, pitch, yaw, gripper = (b if math.isnan(r) else r for r, b in zip(row, self.before))
        return Setpoint(depth, roll, pitch, yaw, gripper > 0.5)
