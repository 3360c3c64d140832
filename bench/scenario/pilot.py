"""The ``[pilot]`` section: what the teleoperation pilot of Section 5.1 does, and how fast.

Every behaviour of the scripted pilot (:mod:`bench.pilot.scripted`) is a key here, with its
unit and its reason; ``bench list --keys`` prints them.  Human tempo (how long the pilot
looks, waits, settles) cannot be derived from physics: those keys say "assumed" and the
shipped scenarios set them to give the paper's timeline (Section 6).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .schema import rule

OVERSHOOT_RESPONSES = ("nudge", "hold", "none")
PILOT_KINDS = ("grasp", "profile", "log")


def _s(doc: str, minimum: float = 0.0, **kw) -> dict:
    return rule(float, "s", minimum=minimum, doc=doc, **kw)


def _m(doc: str, minimum: float | None = 0.0, **kw) -> dict:
    return rule(float, "m", minimum=minimum, doc=doc, **kw)


@dataclass(frozen=True)
class Pilot:
    """The scripted pilot of the four stages (Section 5.1), or ``kind = "profile"``: the references
    of the [profile] section (bench/scenario/profile.py), or ``kind = "log"``: the setpoints of a
    recorded run (``log``); the other keys are the grasp pilot's."""

    kind: str = field(default="grasp", metadata=rule(str, choices=PILOT_KINDS, doc=(
        "the grasp procedure, the [profile] references, or the setpoints of a recorded run (log)")))
    log: str = field(default="", metadata=rule(str, doc=(
        'kind = "log": the recorded run whose setpoints and gripper requests the pilot replays at their '
        "times, its stages as the log's: a CAN log (.log, .asc, .blf, .csv, optionally .gz) or a telemetry.csv, "
        "relative to the scenario file")))
    nodes: str = field(default="", metadata=rule(str, doc=(
        'kind = "log": a TOML mapping roles to the log\'s node ids (bench judge --nodes), relative to the '
        "scenario file; unset: the bench's ids")))

    # ---- stage 1: dive to the approach depth, search with sonar and camera (Sec. 5.1, abstract)
    approach_depth_m: float = field(default=1.0, metadata=_m(
        "stage 1 hover depth above the object: where the pilot searches and aims from"))
    camera_half_fov_rad: float = field(default=0.5, metadata=rule(float, "rad", minimum=0.05, maximum=1.4, doc=(
        "half the field of view of the downward camera in water: the pilot sees the object when its "
        "horizontal distance is within (height above it) x tan(this) (assumed: 80 degrees in air "
        "through a flat port, about 57 in water)")))
    sonar_sweep_s: float = field(default=6.0, metadata=_s(
        "one scan of the sonar, hovering, when the object is not in the camera's view (assumed: a "
        "mechanical scanning sonar at a few metres' range)", minimum=0.1))
    sonar_bearing_error_rad: float = field(default=0.02, metadata=rule(float, "rad", minimum=0.0, maximum=0.5, doc=(
        "1-sigma bearing error of a sonar fix: the fix misses the object across the beam by range x "
        "this (assumed: about the 2-degree beam of a scanning sonar)")))

    # ---- steadiness the pilot waits for before each move
    settle_s: float = field(default=3.0, metadata=_s(
        "how long the robot must stay within the tolerances before the pilot makes the next move (assumed)"))
    position_tol_m: float = field(default=0.04, metadata=_m(
        "horizontal tolerance the pilot flies to (over the aim, at the release point)", exclusive_minimum=True))
    depth_tol_m: float = field(default=0.06, metadata=_m(
        "depth tolerance the pilot waits for before the next move", exclusive_minimum=True))
    level_tol_rad: float = field(default=0.04, metadata=rule(float, "rad", minimum=0.0, exclusive_minimum=True,
                                                             doc="the pilot closes the gripper only with roll "
                                                                 "and pitch within this"))

    # ---- stage 2: aim, descend, close, look; after a miss, back off and aim again
    aim_error_m: float = field(default=0.02, metadata=_m(
        "1-sigma error (per horizontal axis) of the pilot's aim at the grasp point at the first try: what "
        "the camera lets him judge of where the fingers will close"))
    retry_aim_factor: float = field(default=0.5, metadata=rule(float, "1", minimum=0.0, maximum=1.0, doc=(
        "after each miss the aim error is this times the one before: the camera showed where the "
        "fingers closed against the target")))
    max_tries: int = field(default=6, metadata=rule(int, minimum=1, maximum=50, doc=(
        "the pilot gives up after this many misses and carries on without the object")))
    grasp_descent_rate_mps: float = field(default=0.1, metadata=rule(float, "m/s", minimum=0.0,
                                                                     exclusive_minimum=True, doc=(
        "how fast the pilot lowers the gripper from the approach depth onto the object: slowly, not to "
        "hit it or the floor (assumed)")))
    approach_timeout_s: float = field(default=60.0, metadata=_s(
        "the pilot goes down after this long lining up over the aim, steady or not: in a current the robot "
        "never stays within position_tol_m for settle_s, and a pilot does not wait for a calm moment forever",
        minimum=1.0))
    descend_timeout_s: float = field(default=60.0, metadata=_s(
        "the pilot closes the gripper after this long lining it up, steady or not", minimum=1.0))
    inspect_s: float = field(default=1.0, metadata=_s(
        "after the fingers have closed, how long the pilot looks at the camera before he decides "
        "held or missed (assumed)"))
    back_off_m: float = field(default=0.3, metadata=_m(
        "after a miss the pilot opens and rises this far above the grasp depth, to see the target again"))
    retry_pause_s: float = field(default=6.0, metadata=_s(
        "after a miss, how long the pilot hovers backed off before he aims again (assumed: human tempo; "
        "the shipped scenarios set it to the paper's timeline)"))

    # ---- stage 3: take off to several depths while turning (Sec. 5.1, 6.2.1)
    carry_depths_m: tuple[float, ...] = field(default=(1.3, 0.8, 1.3), metadata=rule("list", "m", minimum=0.0))
    carry_yaws_rad: tuple[float, ...] = field(default=(0.0, 0.8, -0.6),
                                              metadata=rule("list", "rad", minimum=-math.pi, maximum=math.pi))
    carry_hold_s: float = field(default=40.0, metadata=_s(
        "how long the pilot holds each carry depth (without release_at_s)", minimum=1.0))
    release_at_s: float | None = field(default=None, metadata=_s(
        "when the pilot plans to open the gripper (the length of his test): the carry holds share the time "
        "left after the grasp, less carry_allow_s; unset: each depth is held carry_hold_s"))
    carry_allow_s: float = field(default=60.0, metadata=_s(
        "with release_at_s: the time the pilot leaves himself to fly to the release point"))
    carry_hold_min_s: float = field(default=20.0, metadata=_s(
        "with release_at_s: after a late grasp the holds shrink to no less than this", minimum=1.0))

    # ---- stage 4: carry to the release point, open, watch
    release_x_m: float = field(default=0.0, metadata=rule(float, "m"))
    release_y_m: float = field(default=0.0, metadata=rule(float, "m"))
    release_depth_m: float = field(default=1.2, metadata=_m("depth of the release"))
    release_radius_m: float = field(default=0.3, metadata=_m(
        "zone of the release point: the pilot opens, steady, within a third of it (or after carry_timeout_s "
        "wherever he is); the report draws it", exclusive_minimum=True))
    carry_timeout_s: float = field(default=150.0, metadata=_s(
        "the pilot opens the gripper after this long flying to the release point, steady or not", minimum=1.0))
    release_watch_s: float = field(default=10.0, metadata=_s(
        "after opening, how long the pilot watches the object go before the procedure is done"))

    # ---- the joystick: depth reference, planar guidance
    depth_rate_mps: float = field(default=1.0, metadata=rule(float, "m/s", minimum=0.0, exclusive_minimum=True, doc=(
        "how fast the pilot's stick moves the depth reference (onto the object: grasp_descent_rate_mps); "
        "1 m/s makes a 0.5 m change a step for a depth loop of about 1.5 s rise time, as the paper's 20 % "
        "overshoots on such changes show (Sec. 6.1.1)")))
    horizontal_gain: float = field(default=1.0, metadata=rule(float, "1", minimum=0.0, maximum=10.0,
                                                              doc="scales the pilot's planar guidance"))
    max_tilt_rad: float = field(default=0.25, metadata=rule(float, "rad", minimum=0.0, maximum=0.6, doc=(
        "largest roll or pitch reference the pilot gives to fly sideways (drone-style)")))
    view_tau_s: float = field(default=1.0, metadata=_s(
        "how the pilot's eye smooths the robot's speed seen on the camera and the sonar", exclusive_minimum=True))
    stick_tau_s: float = field(default=1.0, metadata=_s(
        "how smoothly the pilot moves the roll and pitch stick", exclusive_minimum=True))
    tilt_trim_s: float = field(default=30.0, metadata=_s(
        "the pilot holds the roll and pitch stick over when the robot does not get to where he flies it "
        "(its own roll offset eats a small tilt): the horizontal error's integral at this time constant, "
        "at most max_tilt_rad of it; 0: never (assumed: tens of seconds, as depth_trim_s)"))

    # ---- re-commanding during an overshoot (Sec. 6.1.1: "when a change to the reference was made,
    #      the pilot changed the value")
    overshoot_response: str = field(default="nudge", metadata=rule(str, choices=OVERSHOOT_RESPONSES, doc=(
        "what the pilot does when he sees the robot pass a new depth: 'nudge' the reference back against "
        "the overshoot until the robot turns back, 'hold' the depth the robot has reached, or 'none'")))
    overshoot_seen_m: float = field(default=0.05, metadata=_m(
        "the smallest overshoot past a new depth the pilot notices (assumed: the depth readout and the "
        "camera's view of the floor)", exclusive_minimum=True))
    overshoot_min_step_m: float = field(default=0.3, metadata=_m(
        "the pilot watches for an overshoot after a depth change at least this large (the paper's are "
        "about 0.5 m)"))
    reaction_time_s: float = field(default=0.5, metadata=_s(
        "from seeing the overshoot to moving the stick (assumed: a human's visual reaction, 0.2-0.5 s, "
        "and the stick)"))
    nudge_gain: float = field(default=1.0, metadata=rule(float, "1", minimum=0.0, maximum=5.0, doc=(
        "'nudge': the reference moves past the target, against the overshoot, by this times the "
        "overshoot seen")))

    # ---- holding the stick past the goal against a steady offset (Sec. 6.2.1: "there was constant
    #      error between the signals ... the response of the robot follows the reference")
    depth_trim_s: float = field(default=30.0, metadata=_s(
        "a steady depth offset the pilot sees, beyond depth_trim_seen_m, he takes out at this time constant "
        "by holding the stick past the goal (the reference moves, the error between it and the depth stays: "
        "the controller has no integral action); 0: never (assumed: tens of seconds, a human's tempo)"))
    depth_trim_seen_m: float = field(default=0.01, metadata=_m(
        "the smallest steady depth offset the pilot corrects (assumed: the camera's view of the gripper "
        "over the object, the depth readout)"))
