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
"""
from __future__ import annotations

from typing import Mapping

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


def rpm_from_command(unity, params: Mapping[str, float]):
    """Steady rotor speed (rpm, negative in reverse) for a normalised command in [-1, 1] (clipped)."""
    n_max, deadband, reverse_gain = _curve(params)
    u = np.clip(np.asarray(unity, dtype=float), -1.0, 1.0)
    fraction = np.maximum(np.abs(u) - deadband, 0.0) / (1.0 - deadband)
    rpm = np.where(u >= 0, n_max * fraction, -reverse_gain * n_max * fraction)
    return float(rpm) if rpm.ndim == 0 else rpm


def command_from_rpm(rpm, params: Mapping[str, float]):
    """The normalised command in [-1, 1] whose steady speed is ``rpm`` (clipped to the reachable range).

    Zero rpm maps to zero command (the middle of the dead band); any other
    speed to the edge of the dead band plus the linear part.
    """
    n_max, deadband, reverse_gain = _curve(params)
    n = np.asarray(rpm, dtype=float)
    full = np.where(n >= 0, n_max, reverse_gain * n_max)
    fraction = np.minimum(np.abs(n) / full, 1.0)
    unity = np.where(n == 0, 0.0, np.sign(n) * (deadband + (1.0 - deadband) * fraction))
    return float(unity) if unity.ndim == 0 else unity


def raw_from_unity(unity) -> int | np.ndarray:
    """esc.RawCommand value(s): ``round(8191 * unity)`` clipped to +-8191."""
    raw = np.clip(np.rint(np.asarray(unity, dtype=float) * RAW_COMMAND_FULL_SCALE), -RAW_COMMAND_FULL_SCALE,
                  RAW_COMMAND_FULL_SCALE).astype(int)
    return int(raw) if raw.ndim == 0 else raw


def unity_from_raw(raw) -> float | np.ndarray:
    """Normalised command(s) of esc.RawCommand value(s) (+-8191 full forward/reverse)."""
    unity = np.clip(np.asarray(raw, dtype=float) / RAW_COMMAND_FULL_SCALE, -1.0, 1.0)
    return float(unity) if unity.ndim == 0 else unity
