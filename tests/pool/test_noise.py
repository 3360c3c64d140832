"""The random processes of the pool models: the Gauss-Markov process, its statistics, one generator per process, and
normals drawn in blocks."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.pool.noise import BLOCK, GaussMarkov, Normals, stream

H = 0.01                 # s, the bench's step


def autocorrelation(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float((x[:-lag] * x[lag:]).mean() / (x * x).mean())


def test_mean_std_and_autocorrelation_at_lag_T_match_the_process():
    """sigma 0.3, T = 2 s over 4000 T: mean 0 and std sigma within their sampling errors, and the
    autocorrelation at lag T is e^-1 (the exact discretisation a = exp(-h / T))."""
    sigma, T = 0.3, 2.0
    steps = int(4000 * T / H)
    x = GaussMarkov(sigma, T, H, stream(7, "test"), channels=1).series(steps)[:, 0]
    independent = steps * H / (2 * T)                           # effective samples of a process of time T
    assert abs(x.mean()) < 4 * sigma / math.sqrt(independent)
    assert x.std() == pytest.approx(sigma, rel=0.04)
    lag = round(T / H)
    assert autocorrelation(x, lag) == pytest.approx(math.exp(-1.0), abs=0.03)
    assert autocorrelation(x, 3 * lag) == pytest.approx(math.exp(-3.0), abs=0.03)
    assert autocorrelation(x, 1) == pytest.approx(math.exp(-H / T), abs=1e-3)


def test_channels_have_their_own_sigma_and_are_uncorrelated():
    x = GaussMarkov((0.1, 0.0, 0.5), 0.5, H, stream(3, "test"), channels=3).series(200_000)
    assert x[:, 0].std() == pytest.approx(0.1, rel=0.05)
    assert np.all(x[:, 1] == 0.0)
    assert x[:, 2].std() == pytest.approx(0.5, rel=0.05)
    assert abs(np.corrcoef(x[:, 0], x[:, 2])[0, 1]) < 0.05


def test_it_starts_from_its_stationary_law():
    """x_0 ~ N(0, sigma^2): over many processes the first values already have std sigma."""
    first = [GaussMarkov(2.0, 30.0, H, stream(seed, "test")).x[0] for seed in range(2000)]
    assert np.std(first) == pytest.approx(2.0, rel=0.06)


def test_same_seed_same_series_and_another_seed_or_channel_another_series():
    def series(seed, channel="a"):
        return GaussMarkov(1.0, 1.0, H, stream(seed, "model", channel)).series(1500)

    assert np.array_equal(series(4), series(4))
    assert not np.array_equal(series(4), series(5))
    assert not np.array_equal(series(4, "a"), series(4, "b"))


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError):
        GaussMarkov(1.0, 0.0, H, stream(0, "x"))
    with pytest.raises(ValueError):
        GaussMarkov((1.0, 2.0), 1.0, H, stream(0, "x"), channels=3)


def test_each_step_is_the_recursion_with_white_standard_normal_innovations():
    """(x_{k+1} - a x_k) / (sigma sqrt(1 - a^2)) is N(0, 1) and white, across the blocks the values are
    computed in."""
    sigma, T = 0.7, 0.3
    gm = GaussMarkov(sigma, T, H, stream(11, "test"))
    x = gm.series(100_000)[:, 0]
    a = math.exp(-H / T)
    w = (x[1:] - a * x[:-1]) / (sigma * math.sqrt(1 - a * a))
    assert w.mean() == pytest.approx(0.0, abs=0.01) and w.std() == pytest.approx(1.0, rel=0.01)
    assert abs(autocorrelation(w, 1)) < 0.01 and abs(autocorrelation(w, 512)) < 0.01


def test_normals_drawn_in_blocks_are_the_generator_s_own_draws_in_order():
    """Normals.take() gives what rng.standard_normal(width) would at each take, across a block's end,
    so drawing in blocks leaves a recorded run's sensor noise as it was."""
    block, one_by_one = np.random.default_rng(11), np.random.default_rng(11)
    normals = Normals(block, 12)
    takes = [normals.take() for _ in range(BLOCK + 3)]
    assert all(len(z) == 12 for z in takes)
    assert np.array_equal(np.array(takes), np.array([one_by_one.standard_normal(12) for _ in range(BLOCK + 3)]))
