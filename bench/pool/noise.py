"""Random processes of the pool models: each from its own generator, drawn in blocks, in a fixed order.

Every process gets a generator of its own, seeded from the run's seed and the name of its
model and channel (:func:`stream`), never the run's shared generator: a model that is off
draws nothing and shifts nobody's series, and the draws of one model do not depend on the
others being on.  Normal variates are drawn in blocks (one numpy call per ``BLOCK`` steps)
and used one by one, so a step costs a few float operations.
"""
from __future__ import annotations

import math
import zlib
from typing import Sequence

import numpy as np

#: Steps of normal variates drawn per numpy call.
BLOCK = 512


def stream(seed: int, model: str, channel: str = "") -> np.random.Generator:
    """The generator of one process: ``default_rng([seed, crc32(model), crc32(channel)])``."""
    return np.random.default_rng([int(seed), zlib.crc32(model.encode()), zlib.crc32(channel.encode())])


def child_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of the sensor model ``name`` of ``[pool.*]``: ``default_rng([seed, crc32("pool." + name)])``.

    Seeded otherwise than :func:`stream` (no channel key) because the sensor models were made so;
    a change would change their draws and so every run with them on."""
    return np.random.default_rng([int(seed), zlib.crc32(f"pool.{name}".encode())])


class Normals:
    """Standard normal variates of one generator, ``width`` per :meth:`take`, drawn ``BLOCK`` takes at a
    time: the same numbers in the same order as ``rng.standard_normal(width)`` at each take (numpy's
    generators draw a block as the concatenation of its rows), at a list lookup per take."""

    def __init__(self, rng: np.random.Generator, width: int):
        self._rng, self.width = rng, int(width)
        self._rows: list[list[float]] = []
        self._i = 0

    def take(self) -> list[float]:
        """The next ``width`` standard normals."""
        i = self._i
        if i >= len(self._rows):
            self._rows = self._rng.standard_normal((BLOCK, self.width)).tolist()
            i = 0
        self._i = i + 1
        return self._rows[i]


class GaussMarkov:
    """First-order Gauss-Markov processes (``channels`` independent ones of the same time constant).

    Exact discretisation of dx = -x/T dt + sigma sqrt(2/T) dW over a step h (Fossen,
    *Handbook of Marine Craft Hydrodynamics*, 2011, models a slowly varying current speed
    the same way; that the pool's disturbances behave so is assumed):

        x_{k+1} = a x_k + sigma sqrt(1 - a^2) w_k,   a = exp(-h / T),   w_k ~ N(0, 1),

    started from its stationary law, x_0 ~ N(0, sigma^2): mean 0, standard deviation sigma
    at every step, autocorrelation exp(-|tau| / T).  ``sigma`` may be a number or one per
    channel (in the unit of the quantity).

    Two ways to draw the w_k, kept apart because they give different random series from the
    same generator, and each model's series is part of its scenarios' recorded behaviour:

    * with ``rng`` (the force models of the pool): x_0 from ``rng``, then the values of a block
      of steps at once from that block's normal variates (the same recursion in closed form:
      x_{k0+n} = a^n x_{k0} + b sum_j a^(n-1-j) w_j, a cumulative sum), so a step costs a lookup;
    * with ``start`` instead (the sensors' slow errors, :mod:`bench.pool.sensing`): x_0 = sigma
      ``start``, then :meth:`drive` one sample at a time with normals the caller draws among the
      other normals of its sample, in its own fixed order.
    """

    def __init__(self, sigma, time_s: float, h_s: float, rng: np.random.Generator | None = None,
                 channels: int | None = None, *, start: Sequence[float] | None = None):
        if (rng is None) == (start is None):
            raise ValueError("GaussMarkov: expected either rng (drawn in blocks) or start (driven per sample)")
        if channels is None:
            channels = 1 if np.ndim(sigma) == 0 else len(sigma)
        if time_s <= 0 or h_s <= 0:
            raise ValueError(f"GaussMarkov: expected time_s > 0 and h_s > 0, got {time_s}, {h_s}")
        sigmas = [float(sigma)] * channels if np.ndim(sigma) == 0 else [float(s) for s in sigma]
        if len(sigmas) != channels or min(sigmas) < 0:
            raise ValueError(f"GaussMarkov: expected {channels} sigma(s) >= 0, got {sigma!r}")
        self.sigma, self.time_s, self.h_s, self.channels = sigmas, float(time_s), float(h_s), channels
        self.a = math.exp(-h_s / time_s)
        self.b = [s * math.sqrt(1.0 - self.a * self.a) for s in sigmas]     # sigma sqrt(1 - a^2)
        self._rng = rng
        if rng is None:
            self.x = tuple(s * w for s, w in zip(sigmas, start))          # x_0: the stationary start
            return
        self._b = np.array(self.b)
        #: steps per block: a^-n stays far from overflow (n h / T <= 300)
        self._n = max(1, min(BLOCK, int(300.0 * time_s / h_s)))
        n = np.arange(self._n)
        self._decay = self.a ** (n + 1)                   # a^(n+1), n = 0 .. block-1
        self._grow = self.a ** (-n.astype(float))         # a^-j
        self._last = np.array(sigmas) * rng.standard_normal(channels)     # x_0: the stationary start
        self.x: tuple[float, ...] = tuple(self._last.tolist())
        self._columns: list[list[float]] = [[] for _ in range(channels)]   # flat lists: no garbage per step
        self._i = 0

    def drive(self, w: Sequence[float]) -> tuple[float, ...]:
        """Advance one step with the standard normals ``w`` (one per channel; a process made with ``start``)."""
        a = self.a
        self.x = x = tuple([a * x + b * z for x, b, z in zip(self.x, self.b, w)])
        return x

    def _refill(self) -> None:
        w = self._rng.standard_normal((self._n, self.channels)) * self._b
        partial = np.cumsum(w * self._grow[:, None], axis=0)              # sum_{j<=n} a^-j b w_j
        block = self._decay[:, None] * (self._last[None, :] + partial / self.a)
        self._last = block[-1]
        self._columns = [block[:, c].tolist() for c in range(self.channels)]
        self._i = 0

    def step(self) -> tuple[float, ...]:
        """Advance one step of ``h_s``; the new values (one per channel)."""
        i = self._i
        if i >= len(self._columns[0]):
            self._refill()
            i = 0
        self._i = i + 1
        c = self._columns
        if self.channels == 3:
            x = (c[0][i], c[1][i], c[2][i])
        elif self.channels == 1:
            x = (c[0][i],)
        else:
            x = tuple(column[i] for column in c)
        self.x = x
        return x

    def series(self, steps: int) -> np.ndarray:
        """The next ``steps`` values, shape (steps, channels) (for tests and plots)."""
        return np.array([self.step() for _ in range(steps)])
