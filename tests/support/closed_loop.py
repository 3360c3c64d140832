"""Step-response measures of the controller tests: overshoot and settling, measured and in theory."""
import math

import numpy as np


def step_metrics(t, x, step, t_step=1.0):
    """Overshoot (fraction of the step) and 2 % settling time (s) relative to the final value."""
    after = t >= t_step
    t, x = t[after] - t_step, x[after]
    x0, final = x[0], x[-100:].mean()
    size = final - x0
    overshoot = max(0.0, (np.max(np.sign(step) * x) - np.sign(step) * final) / abs(size))
    outside = np.nonzero(np.abs(x - final) > 0.02 * abs(size))[0]
    settle = (0.0 if not len(outside) else math.inf if outside[-1] + 1 == len(t)     # not settled in the run
              else t[outside[-1] + 1])
    return overshoot, settle, final


def theory_settling(omega_n, zeta):
    """Exact 2 % settling time of the unit-step response of omega_n^2/(s^2 + 2 zeta omega_n s + omega_n^2)."""
    t = np.linspace(0, 40 / omega_n, 400001)
    if zeta < 1:
        wd = omega_n * math.sqrt(1 - zeta**2)
        y = 1 - np.exp(-zeta * omega_n * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    else:                                    # over-damped: two real poles (zeta = 1 is the limit)
        zeta = max(zeta, 1 + 1e-9)
        s1, s2 = -omega_n * (zeta - math.sqrt(zeta**2 - 1)), -omega_n * (zeta + math.sqrt(zeta**2 - 1))
        y = 1 - (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)
    outside = np.nonzero(np.abs(y - 1) > 0.02)[0]
    return t[outside[-1] + 1]
