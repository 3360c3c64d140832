"""bench.pool.Environment: every model off gives nothing, the same seed the same series, and a model
switched off leaves the others' series as they were."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.pool import Environment
from bench.scenario.pool import MODELS
from bench.scenario.pool.water import MODELS as WATER
from support.pool import ESC, PLANT, outputs, scenario

H = 0.01
ALL = {name: {} for name in WATER}


def trajectory(k: int) -> list[float]:
    """A robot moving about near the surface and the floor, thrusting: y(t_k) for the models."""
    t = k * H
    return outputs(x=1.5 * math.sin(0.05 * t), y=0.8 * math.sin(0.03 * t), z=0.9 + 0.8 * math.sin(0.02 * t),
                   phi=0.05 * math.sin(0.7 * t), theta=0.08 * math.sin(0.5 * t), psi=0.6 * math.sin(0.01 * t),
                   u=0.1 * math.cos(0.05 * t), w=0.02 * math.cos(0.02 * t), du=0.01, q=0.02,
                   **{f"thrust{i}": 6.0 + 3.0 * math.sin(0.3 * t + i) for i in range(1, 5)})


def series(env: Environment, steps: int = 3000) -> np.ndarray:
    rows = []
    for k in range(steps):
        F, M = env.step(k * H, H, trajectory(k))
        rows.append((*F, *M))
    return np.array(rows)


def test_the_pool_declares_these_models_in_water_py():
    assert set(WATER) == {"tether", "current", "waves", "mass", "swing", "jets", "power", "walls"} <= set(MODELS)


@pytest.mark.parametrize("name", sorted(WATER))
def test_a_model_switched_off_or_in_the_ideal_profile_is_not_built_and_gives_nothing(name):
    on = Environment(scenario("bottle", pool={name: {}}), PLANT, ESC)
    for env in (Environment(scenario("bottle", pool={name: {"enabled": False}}), PLANT, ESC),
                Environment(scenario("bottle", pool={name: {}}, **{"scenario.profile": "ideal"}), PLANT, ESC)):
        env.attach([])
        assert not env.acting and env.forces == [] and env.power is None and env.mass is None
        assert env.swing is None and env.jets is None and env.plant_parameters(PLANT) == {}
        assert np.all(series(env, 50) == 0.0)
        assert env.telemetry == [0.0] * 6 + [ESC["voltage"]]
    on.attach([])
    built = {"mass": on.mass is not None and on.plant_parameters(PLANT) != {},
             "power": on.power is not None and not on.acting,
             "jets": on.jets is not None and not on.acting}              # the bottle is too narrow to cross a jet
    assert built.get(name, on.acting and len(on.forces) == 1)           # on: that model and only it


def test_the_same_seed_gives_the_same_series_and_another_seed_another():
    first = series(Environment(scenario(pool=ALL), PLANT, ESC))
    again = series(Environment(scenario(pool=ALL), PLANT, ESC))
    other = series(Environment(scenario(pool=ALL, **{"scenario.seed": 2}), PLANT, ESC))
    assert np.array_equal(first, again)
    assert np.abs(first).max() > 0.01 and not np.array_equal(first, other)


def test_switching_a_model_off_does_not_change_the_others_series():
    """Each model draws from its own generator: the tether's twist and the current's recirculation are
    the same series with or without the other models on."""
    def parts(pool):
        env = Environment(scenario(pool=pool), PLANT, ESC)
        tether = next((m for m in env.forces if m.name == "tether"), None)
        current = next((m for m in env.forces if m.name == "current"), None)
        twist, flow = [], []
        for k in range(2000):
            env.step(k * H, H, trajectory(k))
            twist.append(tether.twist_Nm if tether else None)
            flow.append(tuple(current.flow.x) if current else None)
        return twist, flow

    everything = parts(ALL)
    tether_alone = parts({"tether": {}})
    current_alone = parts({"current": {}})
    assert everything[0] == tether_alone[0] and everything[1] == current_alone[1]
    assert len(set(everything[0])) > 1000                                        # a series, not a constant


def test_the_total_is_the_sum_of_the_models():
    total = series(Environment(scenario(pool={"tether": {}, "current": {}, "waves": {}}), PLANT, ESC))
    parts = sum(series(Environment(scenario(pool={name: {}}), PLANT, ESC)) for name in ("tether", "current", "waves"))
    np.testing.assert_allclose(total, parts, rtol=1e-9, atol=1e-12)
