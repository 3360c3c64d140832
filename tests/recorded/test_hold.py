"""The recorded columns at the AHRS samples: the latest message held, the references interpolated."""
from __future__ import annotations

import numpy as np

from bench.recorded.hold import held, interpolated
from bench.recorded.run import Series


def _series(t, **fields) -> Series:
    return Series(np.asarray(t, float), {k: np.asarray(v, float) for k, v in fields.items()})


def test_held_is_the_latest_message_at_or_before_each_sample():
    s = _series([0.1, 0.2, 0.4], v=[1.0, 2.0, 3.0])
    out = held(s, np.array([0.0, 0.1, 0.15, 0.2, 0.39, 0.4, 9.0]), "v")
    assert np.isnan(out[0]) and list(out[1:]) == [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]


def test_references_are_interpolated_between_setpoints_and_held_across_a_gap():
    s = _series([0.0, 0.1, 0.2, 1.2, 1.3], v=[0.0, 1.0, 1.0, 3.0, 4.0])   # a gap of 1 s after 0.2 s
    t = np.array([-0.05, 0.05, 0.15, 0.7, 1.25, 2.0])
    out = interpolated(s, t, "v")
    assert np.isnan(out[0])
    assert np.allclose(out[1:], [0.5, 1.0, 1.0, 3.5, 4.0])               # held over the gap and after the last


def test_angles_are_interpolated_the_short_way_round():
    s = _series([0.0, 0.1], yaw=[3.1, -3.1])                              # across +-pi: 0.083 rad apart
    mid = interpolated(s, np.array([0.05]), "yaw", angle=True)[0]
    assert abs(abs(mid) - np.pi) < 1e-6
