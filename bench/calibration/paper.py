"""What the paper measured in the pool: the RMS errors of Section 6 and the behaviours it describes.

One source of truth for the paper's results: the calibration (``bench calibrate``) compares
the simulated pool with these, and the procedures' bounds (scenarios/ball.toml, bottle.toml,
plant.toml) are ``BAND_TOP`` times these values (tests/calibration/test_calibrate.py keeps them in step).
"""
from __future__ import annotations

from typing import Mapping, NamedTuple

OBJECTS = ("ball", "bottle", "plant")
AXES = ("depth", "pitch", "roll", "yaw")
UNITS = {"depth": "m", "pitch": "rad", "roll": "rad", "yaw": "rad"}

#: The bounds of the procedures sit at the top of the calibration band: a bound at the median
#: would fail half the seeds of a pool that matches the paper.
BAND = (0.7, 1.3)
BAND_TOP = BAND[1]


class Cell(NamedTuple):
    value: float
    where: str          # the sentence of the paper


#: RMS error of the robot's own sensors over the test, Section 6 (m, rad).
RMS: Mapping[str, Mapping[str, Cell]] = {
    "ball": {
        "depth": Cell(0.0432, "6.1.1: 'The depth controller to take the ball had an error of 0.0432 m'"),
        "pitch": Cell(0.0133, "6.1.2: 'the pitch angle with an error of 0.0133 radians'"),
        "roll": Cell(0.0407, "6.1.2: 'the error was approximately 0.0407 radians'"),
        "yaw": Cell(0.3474, "6.1.2: 'the error was 0.3474 radians'"),
    },
    "bottle": {
        "depth": Cell(0.0822, "6.2.1: 'The error of the depth controller was 0.0822 m'"),
        "pitch": Cell(0.0527, "6.2.2: 'the error was around 0.0527 radians'"),
        "roll": Cell(0.0659, "6.2.2: 'a negative offset when the error was 0.0659 radians'"),
        "yaw": Cell(0.3323, "6.2.2: 'an error of approximately 0.3323 radians'"),
    },
    "plant": {
        "depth": Cell(0.1572, "6.3.1: 'an error of approximately 0.1572 m'"),
        "pitch": Cell(0.0728, "6.3.2: 'the error was 0.0728 radians'"),
        "roll": Cell(0.061, "6.3.2: 'The roll response had an error of 0.061 radians'"),
        "yaw": Cell(0.5164, "6.3.2: 'The yaw had an error of 0.5164'"),
    },
}

#: The metric of each cell, as the procedures' [[bounds]] name it.
METRIC = {"depth": "rmse_depth_m", "pitch": "rmse_pitch_rad", "roll": "rmse_roll_rad", "yaw": "rmse_yaw_rad"}


def bound_limit(obj: str, axis: str) -> float:
    """The procedure's bound on ``axis``: the top of the band around the paper's value."""
    return round(BAND_TOP * RMS[obj][axis].value, 4)


#: Where the paper contradicts itself, the reading taken (docs/calibration.md repeats these).
READINGS = (
    "Pitch noise: 6.1.2 says 'approximately 0.08 radians', 7.2 'up to 0.8 radians'. We take 0.08 rad as the "
    "peak magnitude: 0.8 rad of noise cannot give the 0.0133 rad RMS error of the same test.",
    "Bottle pitch: 7.3 says the bottle's pitch had 'the least error of all experiments', but 6.2.2 gives "
    "0.0527 rad, more than the ball's 0.0133. We take the numbers of Section 6 (ranking ball < bottle < plant).",
    "Bottle timing: 6.2 says the test took 'approximately 11 min' and 6.2.1 that the robot 'took the bottle in "
    "approximately 700 s' (11.7 min). We take the grasp at about 700 s and a test a few minutes longer.",
)
