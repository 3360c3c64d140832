"""Whether a recorded run can be judged as a scenario: the messages it needs, and a log of that procedure.

:func:`require` names the message kinds a use of the run needs (judging needs the depth sensor and the
pilot's setpoints besides the AHRS).  :func:`check_scenario` refuses a log that is not of the scenario's
procedure, each with a :class:`~bench.recorded.log.LogError` that says what does not match:

* it lasts far longer than the scenario's time limit (more than :data:`DURATION_FACTOR` times
  ``[scenario].duration_s``: the bench ends a run at its limit, a pool log has some time around it);
* its depth references never come within :data:`DEPTH_TOL_M` of the scenario's approach depth
  (``[pilot].approach_depth_m``: where every try of the procedure begins), or, once the log has a take-off
  (stage 3), of each of its carry depths (``[pilot].carry_depths_m``).
"""
from __future__ import annotations

import numpy as np

from ..scenario.loader import Scenario
from .log import LogError
from .run import RecordedRun

#: A log longer than this times the scenario's time limit is not a run of it.
DURATION_FACTOR = 1.5
#: How close (m) the log's depth reference must come to a depth of the scenario's pilot.
DEPTH_TOL_M = 0.1

#: What each kind is, for messages naming a missing one.
_WHAT = {"ahrs": "ahrs.Solution from the AHRS", "depth": "air_data.StaticPressure from the depth sensor",
         "setpoint": "udrobot.PilotSetpoint from the pilot station",
         "command": "esc.RawCommand from the controller", "gripper": "hardpoint.Status from the gripper",
         "controller_status": "udrobot.ControllerStatus from the controller",
         **{f"esc{i}": f"esc.Status from ESC {i}" for i in range(1, 5)}}


def require(run: RecordedRun, *kinds: str, why: str = "") -> None:
    """Raise :class:`LogError` naming every kind of ``kinds`` (``"depth"``, ``"setpoint"``, ...) the log has no
    message of, with the node id it was looked for from (``--nodes`` maps another)."""
    missing = [kind for kind in kinds if not len(run.series[kind])]
    if not missing:
        return
    nodes = run.nodes.as_dict()
    role = {"ahrs": "ahrs", "depth": "depth", "setpoint": "pilot", "command": "controller", "gripper": "gripper",
            "controller_status": "controller", **{f"esc{i}": f"esc{i}" for i in range(1, 5)}}
    names = "; ".join(f"no {_WHAT[k]} (node {nodes[role[k]]})" for k in missing)
    raise LogError(f"{run.source}: {names}{f' ({why})' if why else ''}; if that node has another id on this bus, "
                   "map it with --nodes FILE (role = id)")


def check_scenario(run: RecordedRun, scenario: Scenario) -> None:
    """Raise :class:`LogError` when the log is not a run of ``scenario``'s procedure (see the module docstring)."""
    limit = scenario.info.duration_s
    if run.duration_s > DURATION_FACTOR * limit:
        raise LogError(f"{run.source}: the log lasts {run.duration_s:.1f} s, far beyond the time limit of scenario "
                       f"{scenario.name} ({limit:g} s, [scenario].duration_s): is it a log of this procedure?")
    ref = run.telemetry.ref_depth_m
    ref = ref[np.isfinite(ref)]
    pilot = scenario.pilot
    wanted = [("approach depth ([pilot].approach_depth_m)", pilot.approach_depth_m)]
    if any(s.stage >= 3 for s in run.stages):
        wanted += [(f"carry depth {i + 1} ([pilot].carry_depths_m)", d) for i, d in enumerate(pilot.carry_depths_m)]
    for what, depth in wanted:
        if not np.any(np.abs(ref - depth) <= DEPTH_TOL_M):
            raise LogError(f"{run.source}: its depth references ({ref.min():.2f}..{ref.max():.2f} m) never come "
                           f"within {DEPTH_TOL_M:g} m of the {what} of scenario {scenario.name}, {depth:g} m: is it "
                           "a log of this procedure? (set the scenario's keys as the run had them: --set KEY=VALUE)")
