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

import numpy as np

#: Steps of normal variates drawn per numpy call.
BLOCK = 512


def stream(seed: int, model: str, channel: str = "") -> np.random.Generator:
    """The generator of one process: ``default_rng([seed, crc32(model), crc32(channel)])``."""
    return np.random.default_rng([int(seed), zlib.crc32(model.encode()), zlib.crc32(channel.encode())])


class GaussMarkov:
    """First-order Gauss-Markov processes (``channels`` independent ones of the same sigma and time).

    Exact discretisation of dx = -x/T dt + sigma sqrt(2/T) dW over a step h (Fossen,
    *Handbook of Marine Craft Hydrodynamics*, 2011, models a slowly varying current speed
    the same way; that the pool's disturbances behave so is assumed):

        x_{k+1} = a x_k + sigma sqrt(1 - a^2) w_k,   a = exp(-h / T),   w_k ~ N(0, 1),

    started from its stationary law, x_0 ~ N(0, sigma^2): mean 0, standard deviation sigma
    at every step, autocorrelation exp(-|tau| / T).  ``sigma`` may be a number or one per
    channel (in the unit of the quantity).
    """

    def __init__(self, sigma, time_s: float, h_s: float, rng: np.random.Generator, channels: int = 1):
        if time_s <= 0 or h_s <= 0:
            raise ValueError(f"GaussMarkov: expected time_s > 0 and h_s > 0, got {time_s}, {h_s}")
        sigmas = [float(sigma)] * channels if np.ndim(sigma) == 0 else [float(s) for s in sigma]
        if len(sigmas) != channels or min(sigmas) < 0:
            raise ValueError(f"GaussMarkov: expected {channels} sigma(s) >= 0, got {sigma!r}")
        self.sigma, self.time_s, self.h_s, self.channels = sigmas, float(time_s), float(h_s), channels
        self.a = math.exp(-h_s / time_s)
        b = math.sqrt(1.0 - self.a * self.a)
        self._b = [s * b for s in sigmas]
        self._rng = rng
        self._block: list[list[float]] = []
        self._i = 0
        self.x = [s * w for s, w in zip(sigmas, self._next())]     # the stationary start

    def _next(self) -> list[float]:
        if self._i >= len(self._block):
            self._block = self._rng.standard_normal((BLOCK, self.channels)).tolist()
            self._i = 0
        row = self._block[self._i]
        self._i += 1
        return row

    def step(self) -> list[float]:
        """Advance one step of ``h_s``; the new values (a list, one per channel)."""
        a, w = self.a, self._next()
        self.x = x = [a * xi + bi * wi for xi, bi, wi in zip(self.x, self._b, w)]
        return x

    def series(self, steps: int) -> np.ndarray:
        """The next ``steps`` values, shape (steps, channels) (for tests and plots)."""
        return np.array([self.step() for _ in range(steps)])
