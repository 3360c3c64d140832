"""Blue Robotics T200 thruster behind a DroneCAN ESC: command <-> steady rotor speed.

Shared by the emulated ESCs (bench/devices/esc.py) and the controller, which
inverts the curve to turn a wanted rotor speed into an esc.RawCommand.  Reads
nothing but the ``[esc]`` values it is given (``bench.params.load().values("esc")``):

``n_max`` (rpm at full command), ``deadband`` (half-width around zero, fraction of
full command), ``reverse_gain`` (full-reverse speed as a fraction of ``n_max``).

Curve: zero inside the dead band, then linear up to ``n_max`` forward and
``reverse_gain * n_max`` in reverse, as the T200 bench data are near linear in
PWM outside the dead band.  ``unity`` is the normalised command in [-1, 1];
``esc.RawCommand`` carries ``cmd = RAW_COMMAND_FULL_SCALE * unity``.

Speed: finite Python numbers (and short sequences of them, as the four
thrusters are) take a scalar path of plain float arithmetic, the same IEEE
operations numpy does, so the results are identical (tests/test_t200.py);
anything else (arrays, NaN, infinity) goes through numpy.
"""
from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

from bench.canbus.ids import RAW_COMMAND_FULL_SCALE

_KEYS = ("n_max", "deadband", "reverse_gain")


def _curve(params: Mapping[str, float]) -> tuple[float, float, float]:
    try:
        n_max, deadband, reverse_gain = (float(params[key]) for key in _KEYS)
    except KeyError as exc:
        raise KeyError(f"T200 curve: esc parameter {exc.args[0]!r} missing; expected {', '.join(_KEYS)}") from None
    if not (n_max > 0 and 0 <= deadband < 1 and reverse_gain > 0):
        raise ValueError(
            f"T200 curve: expected n_max > 0 rpm, 0 <= deadband < 1, reverse_gain > 0; got "
            f"n_max={n_max}, deadband={deadband}, reverse_gain={reverse_gain}"
        )
    return n_max, deadband, reverse_gain


def _scalars(value) -> list | None:
    """``value`` as a list of finite Python numbers, with the shape it came in (None: use numpy)."""
    if type(value) in (float, int):
        items = [value]
    elif type(value) in (list, tuple) or (type(value) is np.ndarray and value.ndim == 1):
        items = value.tolist() if type(value) is np.ndarray else list(value)
        if not all(type(x) in (float, int) for x in items):
            return None
    else:
        return None
    return items if all(math.isfinite(x) for x in items) else None


def _fast(value, scalar: Callable, dtype) -> float | int | np.ndarray | None:
    items = _scalars(value)
    if items is None:
        return None
    if type(value) in (float, int):
        return scalar(items[0])
    return np.array([scalar(x) for x in items], dtype=dtype)


class Curve:
    """The curve of one set of ``[esc]`` values, checked once, for one finite number at a time
    (the functions below take numbers, sequences and arrays, and give the same results)."""

    def __init__(self, params: Mapping[str, float]):
        self.n_max, self.deadband, self.reverse_gain = _curve(params)

    def rpm(self, u: float) -> float:
        """Steady rotor speed (rpm) of the normalised command ``u`` (clipped to [-1, 1])."""
        u = max(-1.0, min(1.0, float(u)))
        fraction = max(abs(u) - self.deadband, 0.0) / (1.0 - self.deadband)
        return self.n_max * fraction if u >= 0 else -self.reverse_gain * self.n_max * fraction

    def command(self, n: float) -> float:
        """The normalised command whose steady speed is ``n`` rpm (see :func:`command_from_rpm`)."""
        n = float(n)
        if n == 0:
            return 0.0
        full = self.n_max if n >= 0 else self.reverse_gain * self.n_max
        return math.copysign(1.0, n) * (self.deadband + (1.0 - self.deadband) * min(abs(n) / full, 1.0))

    def raw(self, n: float) -> int:
        """The esc.RawCommand value for a steady speed of ``n`` rpm."""
        return _raw_scalar(self.command(n))


def rpm_from_command(unity, params: Mapping[str, float]):
    """Steady rotor speed (rpm, negative in reverse) for a normalised command in [-1, 1] (clipped)."""
    curve = Curve(params)
    n_max, deadband, reverse_gain = curve.n_max, curve.deadband, curve.reverse_gain
    fast = _fast(unity, curve.rpm, float)
    if fast is not None:
        return fast
    u = np.clip(np.asarray(unity, dtype=float), -1.0, 1.0)
    fraction = np.maximum(np.abs(u) - deadband, 0.0) / (1.0 - deadband)
    rpm = np.where(u >= 0, n_max * fraction, -reverse_gain * n_max * fraction)
    return float(rpm) if rpm.ndim == 0 else rpm


def command_from_rpm(rpm, params: Mapping[str, float]):
    """The normalised command in [-1, 1] whose steady speed is ``rpm`` (clipped to the reachable range).

    Zero rpm maps to zero command (the middle of the dead band); any other
    speed to the edge of the dead band plus the linear part.
    """
    curve = Curve(params)
    n_max, deadband, reverse_gain = curve.n_max, curve.deadband, curve.reverse_gain
    fast = _fast(rpm, curve.command, float)
    if fast is not None:
        return fast
    n = np.asarray(rpm, dtype=float)
    full = np.where(n >= 0, n_max, reverse_gain * n_max)
    fraction = np.minimum(np.abs(n) / full, 1.0)
    unity = np.where(n == 0, 0.0, np.sign(n) * (deadband + (1.0 - deadband) * fraction))
    return float(unity) if unity.ndim == 0 else unity


def raw_from_unity(unity) -> int | np.ndarray:
    """esc.RawCommand value(s): ``round(8191 * unity)`` clipped to +-8191."""
    fast = _fast(unity, _raw_scalar, int)
    if fast is not None:
        return fast
    raw = np.clip(np.rint(np.asarray(unity, dtype=float) * RAW_COMMAND_FULL_SCALE), -RAW_COMMAND_FULL_SCALE,
                  RAW_COMMAND_FULL_SCALE).astype(int)
    return int(raw) if raw.ndim == 0 else raw


def unity_from_raw(raw) -> float | np.ndarray:
    """Normalised command(s) of esc.RawCommand value(s) (+-8191 full forward/reverse)."""
    if type(raw) is int:                      # what a decoded RawCommand holds: always finite
        return _unity_scalar(raw)
    fast = _fast(raw, _unity_scalar, float)
    if fast is not None:
        return fast
    unity = np.clip(np.asarray(raw, dtype=float) / RAW_COMMAND_FULL_SCALE, -1.0, 1.0)
    return float(unity) if unity.ndim == 0 else unity


def _raw_scalar(unity: float) -> int:
    # round() of a float rounds half to even, as np.rint does
    return max(-RAW_COMMAND_FULL_SCALE, min(RAW_COMMAND_FULL_SCALE, round(float(unity) * RAW_COMMAND_FULL_SCALE)))


def _unity_scalar(raw: float) -> float:
    return max(-1.0, min(1.0, float(raw) / RAW_COMMAND_FULL_SCALE))
