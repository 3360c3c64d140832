"""[pool.waves] and [pool.current]: the waves' force and moment by linear deep-water theory, vanishing
at depth; the recirculation's statistics; the thruster wash growing near the floor and the walls."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.pool.current import CurrentModel
from bench.pool.frames import Motion
from bench.pool.waves import WavesModel
from bench.scenario.pool.water import Current, Waves
from support.pool import PLANT, outputs

H = 0.01


def wave_series(model: WavesModel, depth: float, seconds: float, **motion) -> np.ndarray:
    rows = []
    m = Motion(outputs(z=depth, **motion))
    for k in range(round(seconds / H)):
        acc = [0.0] * 6
        model.add(k * H, H, m, acc)
        rows.append(acc)
    return np.array(rows)


def test_the_waves_force_and_moment_have_the_amplitudes_and_period_of_linear_theory():
    spec = Waves(source="assumed", height_m=0.02, period_s=1.2, direction_rad=0.0, shape_m2=0.01)
    waves = WavesModel(spec, PLANT, seed=2, h_s=H)
    omega = 2 * math.pi / 1.2
    k = omega ** 2 / PLANT["g"]
    zeta, V, rho, g = 0.01, PLANT["volume"], PLANT["rho"], PLANT["g"]
    depth = 0.3
    rows = wave_series(waves, depth, 12.0)
    decay = math.exp(-k * depth)
    heave = (rho * V + PLANT["Z_wdot"]) * omega ** 2 * zeta * decay       # (rho V + Z_wdot) a_z
    surge = (rho * V + PLANT["X_udot"]) * omega ** 2 * zeta * decay
    pitch = rho * g * zeta * k ** 2 * V * 0.01 * decay
    assert np.abs(rows[:, 2]).max() == pytest.approx(heave, rel=2e-3)
    assert np.abs(rows[:, 0]).max() == pytest.approx(surge, rel=2e-3)
    assert np.abs(rows[:, 4]).max() == pytest.approx(pitch, rel=2e-3)
    assert np.abs(rows[:, [1, 3, 5]]).max() < 1e-12                        # along x: no sway, roll or yaw
    up = np.nonzero(np.diff(np.sign(rows[:, 2])) > 0)[0]
    assert np.diff(up).mean() * H == pytest.approx(1.2, rel=0.01)          # the wave's period
    # a wave along y rolls instead of pitching
    across = wave_series(WavesModel(Waves(source="assumed", direction_rad=math.pi / 2), PLANT, 2, H), 0.3, 3.0)
    assert np.abs(across[:, 4]).max() < 1e-12 < np.abs(across[:, 3]).max()


def test_the_waves_vanish_at_depth_as_exp_minus_k_z():
    spec = Waves(source="assumed", height_m=0.01, period_s=1.0)
    waves = WavesModel(spec, PLANT, seed=2, h_s=H)
    k = (2 * math.pi) ** 2 / PLANT["g"]
    surface = np.abs(wave_series(waves, 0.0, 2.0)).max(axis=0)
    for depth in (0.5, 1.0, 1.8):
        deep = np.abs(wave_series(waves, depth, 2.0)).max(axis=0)
        np.testing.assert_allclose(deep[[0, 2, 4]], surface[[0, 2, 4]] * math.exp(-k * depth), rtol=2e-3)
    assert np.abs(wave_series(waves, 4.0, 2.0)).max() < 1e-5 * surface[2]
    assert waves.decay(-0.1) == 1.0                                           # out of the water: as at the surface


def test_the_recirculation_is_a_gauss_markov_force_of_the_given_sigmas():
    spec = Current(source="assumed", north_std_N=0.2, east_std_N=0.05, down_std_N=0.1, time_s=5.0,
                   wash_fraction=0.0)
    current = CurrentModel(spec, PLANT, seed=4, h_s=H)
    assert current.wash is None
    rows = []
    m = Motion(outputs(z=1.0, thrust1=10.0, thrust2=10.0, thrust3=10.0, thrust4=10.0))
    for k in range(300_000):
        acc = [0.0] * 6
        current.add(k * H, H, m, acc)
        rows.append(acc)
    rows = np.array(rows)
    np.testing.assert_allclose(rows[:, :3].std(axis=0), [0.2, 0.05, 0.1], rtol=0.08)
    assert np.abs(rows[:, 3:]).max() == 0.0                                    # at the body origin: no moment


def test_the_wash_grows_near_the_floor_and_the_walls_and_with_the_thrust():
    spec = Current(source="assumed", north_std_N=0.0, east_std_N=0.0, down_std_N=0.0, wash_fraction=0.05,
                   wash_length_m=0.25)
    current = CurrentModel(spec, PLANT, seed=4, h_s=H)
    assert current.flow is None
    thrust = {f"thrust{i}": 8.0 for i in range(1, 5)}
    floor = PLANT["floor_depth"]
    centre = current.wash_scale(Motion(outputs(x=0.0, y=0.0, z=1.0, **thrust)))
    low = current.wash_scale(Motion(outputs(x=0.0, y=0.0, z=floor - 0.3, **thrust)))
    wall = current.wash_scale(Motion(outputs(x=1.8, y=-0.9, z=1.0, **thrust)))
    total = 0.05 * 32.0
    assert low[2] == pytest.approx(total * math.exp(-0.3 / 0.25)) and low[2] > 10 * centre[2]
    assert wall[0] == pytest.approx(total * math.exp(-0.2 / 0.25)) and wall[0] > 10 * centre[0]
    assert wall[1] == pytest.approx(total * math.exp(-0.1 / 0.25))
    assert current.wash_scale(Motion(outputs(x=1.8, z=floor - 0.3))) == (0.0, 0.0, 0.0)   # thrusters off
