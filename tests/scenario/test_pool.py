"""The [pool.*] sections and [scenario].profile: validation, the ideal profile, --profile."""
from __future__ import annotations

import pytest

from bench.scenario.loader import load
from bench.scenario.pool import MODELS
from bench.scenario.schema import ScenarioError
from bench.scenario.resolve import resolve_scenario as scenario_path


def test_an_unknown_pool_model_names_the_file_the_key_and_the_models():
    with pytest.raises(ScenarioError) as err:
        load(scenario_path("ball"), overrides={"pool.nonsense.x_m": 1.0})
    text = str(err.value)
    assert "ball.toml" in text and "[pool.nonsense]" in text and "unknown model" in text


def test_a_profile_outside_pool_and_ideal_is_refused():
    with pytest.raises(ScenarioError) as err:
        load(scenario_path("ball"), overrides={"scenario.profile": "bathtub"})
    assert "[scenario].profile" in str(err.value) and "'ideal'" in str(err.value)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_declared_model_needs_a_source_and_is_off_in_the_ideal_profile(name):
    with pytest.raises(ScenarioError) as err:
        load(scenario_path("ball"), overrides={f"pool.{name}.enabled": True, f"pool.{name}.source": " "})
    assert f"[pool.{name}].source" in str(err.value)
    on = load(scenario_path("ball"), overrides={f"pool.{name}.enabled": True, f"pool.{name}.source": "assumed"})
    assert on.pool.get(name) is not None
    ideal = load(scenario_path("ball"), overrides={f"pool.{name}.enabled": True, f"pool.{name}.source": "assumed",
                                                   "scenario.profile": "ideal"})
    assert ideal.pool.get(name) is None and ideal.pool.active() == {}
    off = load(scenario_path("ball"), overrides={f"pool.{name}.enabled": False})
    assert off.pool.get(name) is None
