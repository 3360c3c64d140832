"""The time base of a recorded run: every message on the AHRS's clock, from its first sample.

A log holds two kinds of times: the frame's, from the logger's clock (a PC's wall clock: Unix time, late
by the logger's jitter), and, in ahrs.Solution and udrobot.PilotSetpoint, the sample's own
uavcan.Timestamp, from its sender's clock.  The AHRS's clock is the run's (the controller's contract: the
message timestamps, never the wall clock), so:

* an AHRS sample is at its own timestamp;
* a message of another stamped kind at its timestamp moved onto the logger's clock by that kind's
  :class:`ClockFit`, then onto the AHRS's by the AHRS's fit;
* any other message at its frame's time moved onto the AHRS's clock by the AHRS's fit.

A fit is ``frame = offset + rate * stamp``: the rate by least squares (the two clocks drift apart by
their crystals' tolerance, tens of ppm), the offset the median of what is left, so the logger's jitter
does not move it.  Times are integer microseconds, so that a message stamped at a sample's time counts at
that sample (a log the bench wrote stamps a step's traffic with the step's time).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

#: A fitted rate further from 1 than this is no clock of the log (timestamps in other units, or garbage).
MAX_RATE_ERROR = 0.01
#: Below this span (s) of samples the rate is taken as 1 (too short to tell a drift from the jitter).
MIN_FIT_SPAN_S = 10.0


@dataclass(frozen=True)
class ClockFit:
    """``frame_us = offset_us + rate * stamp_us`` of one sender's clock against the logger's."""

    offset_us: float = 0.0
    rate: float = 1.0

    def to_frame(self, stamp_us: np.ndarray) -> np.ndarray:
        return self.offset_us + self.rate * stamp_us

    def from_frame(self, frame_us: np.ndarray) -> np.ndarray:
        return (frame_us - self.offset_us) / self.rate


def fit(stamp_us: np.ndarray, frame_us: np.ndarray) -> ClockFit | None:
    """The fit of a sender's timestamps against its frames' times, None when they do not place its samples
    (unset: 0 is "unknown" in uavcan.Timestamp, though a clock that starts with the log may stamp its first
    sample 0; going back; or not a clock of the log's rate)."""
    stamp, frame = np.asarray(stamp_us, float), np.asarray(frame_us, float)
    if not len(stamp) or np.any(stamp[1:] <= 0) or np.any(np.diff(stamp) < 0):
        return None
    s0, f0 = stamp[0], frame[0]                             # centred: Unix-time microseconds are large
    rate = 1.0
    if stamp[-1] - s0 >= MIN_FIT_SPAN_S * 1e6:
        rate = float(np.polyfit(stamp - s0, frame - f0, 1)[0])
        if abs(rate - 1.0) > MAX_RATE_ERROR:
            return None
    offset = f0 - rate * s0 + float(np.median((frame - f0) - rate * (stamp - s0)))
    return ClockFit(offset, rate)


def place(rows: Mapping[str, Sequence[tuple]], stamped: Mapping[str, bool]) -> tuple[dict[str, np.ndarray],
                                                                                     dict[str, str]]:
    """Each kind's times (integer us, from the first AHRS sample) from its ``rows`` of (frame time us, own
    timestamp us or None, ...); and how each kind was placed (``time_base``)."""
    fits = {kind: fit(np.array([r[1] for r in rows[kind]]), np.array([r[0] for r in rows[kind]]))
            for kind, yes in stamped.items() if yes and rows[kind]}
    ahrs = fits.get("ahrs") or ClockFit()
    out: dict[str, np.ndarray] = {}
    time_base: dict[str, str] = {}
    for kind, items in rows.items():
        frame = np.array([r[0] for r in items], dtype=float)
        own = fits.get(kind)
        if kind == "ahrs" and own is not None:
            t = np.array([r[1] for r in items], dtype=float)
            time_base[kind] = "own timestamp"
        elif own is not None:
            t = ahrs.from_frame(own.to_frame(np.array([r[1] for r in items], dtype=float)))
            time_base[kind] = "own timestamp"
        else:
            t = ahrs.from_frame(frame)
            time_base[kind] = "frame time"
        out[kind] = np.round(t).astype(np.int64)
    t0 = int(out["ahrs"][0])
    return {kind: t - t0 for kind, t in out.items()}, time_base
