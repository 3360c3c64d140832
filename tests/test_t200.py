"""bench.t200: the scalar path for plain numbers gives bit for bit what the numpy path gives."""
from __future__ import annotations

import struct

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bench import params, t200

ESC = params.load().values("esc")
EDGES = [0.0, -0.0, 1.0, -1.0, 1.5, -1.5, 1e-300, -1e-300, ESC["deadband"], -ESC["deadband"], 0.5 / 8191,
         -0.5 / 8191, 1.5 / 8191, 2.5 / 8191, ESC["n_max"], -ESC["n_max"] * ESC["reverse_gain"], 1e9, -1e9]


def _bits(value) -> list:
    return [struct.pack("<d", float(x)) for x in np.ravel(value)]


def _same(fast, slow) -> None:
    assert type(fast) is type(slow) or (isinstance(fast, np.ndarray) and isinstance(slow, np.ndarray))
    if isinstance(slow, np.ndarray):
        assert fast.dtype == slow.dtype and fast.shape == np.ravel(slow).shape
    assert _bits(fast) == _bits(slow)


def _check(x: float) -> None:
    for function in (lambda v: t200.rpm_from_command(v, ESC), lambda v: t200.command_from_rpm(v, ESC),
                     t200.raw_from_unity, t200.unity_from_raw):
        slow = function(np.float64(x))             # numpy scalars take the numpy path
        _same(function(x), slow)
        row = [x, -x, 0.5 * x]
        _same(function(row), function(np.array([row])).ravel())   # 2-D arrays take the numpy path too
        _same(function(np.array(row)), function(np.array([row])).ravel())


def test_edges_and_special_values():
    for x in EDGES:
        _check(x)
    for x in (float("nan"), float("inf"), -float("inf")):   # numpy path: same results as before
        assert _bits(t200.rpm_from_command([x], ESC)) == _bits(t200.rpm_from_command(np.array([x]), ESC))
    assert t200.raw_from_unity(3) == 8191 and type(t200.raw_from_unity(0.2)) is int
    assert t200.unity_from_raw([]).shape == (0,)


@settings(max_examples=400, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-2e4, max_value=2e4))
def test_scalar_path_equals_numpy(x):
    _check(x)


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=-20000, max_value=20000))
def test_integer_commands_equal_numpy(raw):
    _check(raw)


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-2e4, max_value=2e4, allow_nan=False))
def test_the_checked_once_curve_equals_the_numpy_path(x):
    curve = t200.Curve(ESC)
    _same(curve.rpm(x / 1e4), t200.rpm_from_command(np.float64(x / 1e4), ESC))
    _same(curve.command(x), t200.command_from_rpm(np.float64(x), ESC))
    assert curve.raw(x) == int(t200.raw_from_unity(t200.command_from_rpm(np.float64(x), ESC)))
    for edge in EDGES:
        _same(curve.rpm(edge), t200.rpm_from_command(np.float64(edge), ESC))
        _same(curve.command(edge), t200.command_from_rpm(np.float64(edge), ESC))
