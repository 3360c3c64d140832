"""make_pilot builds the pilot of [pilot].kind, and each is what the master calls (the Pilot protocol)."""
from __future__ import annotations

import pytest

from bench.pilot import Pilot, Setpoint, View, make_pilot
from bench.pilot.profile import ProfilePilot
from bench.pilot.scripted import ScriptedPilot
from bench.scenario.loader import load
from bench.scenario.resolve import resolve_scenario


@pytest.mark.parametrize("name, kind", [("ball", ScriptedPilot), ("profiles/depth_steps", ProfilePilot)])
def test_make_pilot_builds_the_kind_of_the_scenario_and_it_flies_as_the_master_asks(name, kind):
    s = load(resolve_scenario(name))
    pilot = make_pilot(s, 0.25, lambda holding: (1.0, -1.0), 0.5)
    assert type(pilot) is kind and isinstance(pilot, Pilot)
    st = s.start
    sp = pilot.update(View(0.0, st.x_m, st.y_m, st.depth_m, st.yaw_rad, 0.0, 0.0, st.x_m, st.y_m, 0.0, False))
    assert isinstance(sp, Setpoint) and sp.depth_m >= 0.0
    assert pilot.stage >= 0 and pilot.try_number == 0 and pilot.tries_at_capture == 0
    assert pilot.finished_at_s is None
