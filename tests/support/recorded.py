"""Logs for the recorded-run tests: the bench's own runs, and their bus.log rewritten as users' logs come.

``QUICK`` is a whole ball procedure made short (the robot starts above the ball, two carry depths held
8 s each, the release point near): about 100 s of simulated time with the four stages, a grasp and a
release.  The rewriting helpers read a log with python-can's reader and write another with its writers
(the suffix picks the format), changing frames on the way.
"""
from __future__ import annotations

import random
from pathlib import Path
from typing import Callable, Iterable, Iterator

import can

from bench import api

#: The shortened ball (``bench run ball --set KEY=VALUE`` for each item).
QUICK = {"start.x_m": 0.2, "start.y_m": 0.1, "start.depth_m": 0.9, "pilot.carry_depths_m": [1.0, 0.6],
         "pilot.carry_yaws_rad": [0.3, 0.0], "pilot.release_at_s": 0.0, "pilot.carry_hold_min_s": 8.0,
         "pilot.release_x_m": -0.4, "pilot.release_y_m": 0.3, "scenario.duration_s": 200.0}


def set_options(overrides: dict) -> list[str]:
    """``--set KEY=VALUE`` options of ``overrides`` (TOML values)."""
    out = []
    for key, value in overrides.items():
        text = "[" + ", ".join(repr(float(v)) for v in value) + "]" if isinstance(value, list) else repr(value)
        out += ["--set", f"{key}={text}"]
    return out


def bench_run(out: Path, overrides: dict, bus: str | None = None) -> api.Result:
    """A real run of the ball with ``overrides`` (its folder holds bus.log, telemetry.csv, summary.json)."""
    return api.run(api.load("ball", overrides), out, report=False, bus=bus)


def frames(path: Path) -> Iterator[can.Message]:
    with can.LogReader(path) as reader:
        yield from reader


def rewrite(source: Path, target: Path, change: Callable[[Iterable[can.Message]], Iterable[can.Message]] = iter
            ) -> Path:
    """``target`` (its suffix the format) with the frames of ``source`` passed through ``change``."""
    writer = can.Logger(target)
    try:
        for frame in change(frames(source)):
            writer.on_message_received(frame)
    finally:
        writer.stop()
    return target


def first_seconds(seconds: float) -> Callable:
    def change(items):
        for f in items:
            if f.timestamp > seconds:
                return
            yield f
    return change


def wall_clock(start: float = 1.78e9, jitter_s: float = 0.0015, gaps: Iterable[tuple[float, float]] = (),
               drift: float = 0.0, seed: int = 7) -> Callable:
    """Frame times as a logger on a PC writes them: Unix time on a clock ``drift`` faster (1e-4: 100 ppm)
    than the robot's, each frame late by up to ``jitter_s``, the frames between ``(t0, t1)`` of each gap
    gone (the logger missed them)."""
    rng = random.Random(seed)
    gaps = tuple(gaps)

    def change(items):
        for f in items:
            if any(t0 <= f.timestamp < t1 for t0, t1 in gaps):
                continue
            f.timestamp = start + f.timestamp * (1.0 + drift) + rng.uniform(0.0, jitter_s)
            yield f
    return change


def drop(fraction: float, seed: int = 3) -> Callable:
    rng = random.Random(seed)
    return lambda items: (f for f in items if rng.random() >= fraction)


def remap(ids: dict[int, int]) -> Callable:
    """Source node ids of message frames changed (``{old: new}``)."""
    def change(items):
        for f in items:
            source = f.arbitration_id & 0x7F
            if source in ids:
                f.arbitration_id = (f.arbitration_id & ~0x7F) | ids[source]
            yield f
    return change


def without(*data_type_ids: int) -> Callable:
    """The message frames of these data type ids left out."""
    def change(items):
        for f in items:
            service = f.arbitration_id & 0x80
            if service or ((f.arbitration_id >> 8) & 0xFFFF) not in data_type_ids:
                yield f
    return change
