"""The procedure's stages found in a recorded run, as the bench's pilot defines them (Section 5.1).

From what the log holds (the setpoints' depth reference and gripper request, the gripper's status),
after the pre-roll (stage 0: until the pilot's first setpoint arms the robot):

* stage 1 (descend) from the start to the pilot's first gripper close request;
* stage 2 (grasp) from there; each close request is a try (``try`` counts them);
* stage 3 (take off) from the pilot's first deliberate depth change (a move of the depth reference of
  at least :data:`DELIBERATE_M`) after the grasp (the gripper holds a payload: hardpoint.Status reports
  its weight), or, when nothing was grasped, after the last close request was withdrawn;
* stage 4 (carry and release) after the take-off depths: with ``carry_depths`` (how many depths the
  pilot holds, e.g. the scenario's ``[pilot].carry_depths_m``) at the first deliberate change the holds'
  regular period says comes after them; without, at the last deliberate change before the release
  request (the pilot's move to the release depth); at the release request when neither is found.

Against the bench's own ``stage`` column on its runs: stage changes within a step or two of its
(the log's 10 Hz setpoints; ``tests/recorded/test_stages.py`` states the tolerance).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from ..telemetry import StageInterval

#: A move of the depth reference at least this large (m) is the pilot's new goal, not his re-command on an
#: overshoot or his trim (a few centimetres).
DELIBERATE_M = 0.1
#: Reference changes closer than this (s) are one move (the stick's ramp, sent at the setpoints' rate).
_MOVE_GAP_S = 0.35


def deliberate_moves(t: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Start times (s) of the depth reference's moves of at least :data:`DELIBERATE_M`."""
    ok = np.isfinite(ref)
    t, ref = t[ok], ref[ok]
    k = np.flatnonzero(np.abs(np.diff(ref)) > 1e-6) + 1
    if not k.size:
        return np.empty(0)
    groups = np.split(k, np.flatnonzero(np.diff(t[k]) > _MOVE_GAP_S) + 1)
    return np.array([t[g[0]] for g in groups if abs(ref[g[-1]] - ref[g[0] - 1]) >= DELIBERATE_M])


def _rises(flag: np.ndarray) -> np.ndarray:
    on = np.nan_to_num(flag) > 0.5
    return np.flatnonzero(on[1:] & ~on[:-1]) + 1


def _falls(flag: np.ndarray) -> np.ndarray:
    on = np.nan_to_num(flag) > 0.5
    return np.flatnonzero(~on[1:] & on[:-1]) + 1


def find_stages(columns: Mapping[str, np.ndarray], carry_depths: int | None = None
                ) -> tuple[list[StageInterval], list[dict], np.ndarray, np.ndarray]:
    """(stage intervals, events, ``stage`` column, ``try`` column) of the columns of a recorded run
    (``time_s``, ``ref_depth_m``, ``gripper_cmd``, ``payload_attached``; ``armed`` when known).

    Stage 0 (the pre-roll) lasts until the first setpoint that arms the robot (with no ``armed`` column:
    the first setpoint): before it the log has no references to track."""
    t = columns["time_s"]
    stage, events, tries = _procedure(columns, carry_depths)
    armed = columns.get("armed")
    started = np.isfinite(columns["ref_depth_m"]) & (np.nan_to_num(armed) > 0.5 if armed is not None else True)
    first = int(np.argmax(started)) if started.any() else len(t)
    stage[:first] = 0
    return _intervals(t, stage), _with_release(events, t, columns), stage, tries


def _procedure(columns: Mapping[str, np.ndarray], carry_depths: int | None) -> tuple[np.ndarray, list, np.ndarray]:
    """The stages 1-4 (see the module docstring), the try events and the ``try`` column."""
    t = columns["time_s"]
    n = len(t)
    closes = _rises(columns["gripper_cmd"])
    opens = _falls(columns["gripper_cmd"])
    grasps = _rises(columns["payload_attached"])
    tries = np.zeros(n)
    for k in closes:
        tries[k:] += 1
    events = [{"time_s": float(t[k]), "kind": "try", "detail": f"grasp try {i + 1} (gripper close request)"}
              for i, k in enumerate(closes)]
    stage = np.ones(n)
    if not closes.size:
        return stage, events, tries
    stage[closes[0]:] = 2
    moves = deliberate_moves(t, columns["ref_depth_m"])
    if grasps.size:
        after = t[grasps[0]]
        grasp_tries = int(tries[grasps[0]])
        tries = np.minimum(tries, grasp_tries)           # a close request after the grasp is no try
        events.append({"time_s": float(after), "kind": "grasp", "detail": f"payload held (try {grasp_tries})"})
    else:
        later = opens[opens > closes[-1]]
        after = t[later[0]] if later.size else np.inf
    take_off = moves[moves > after]
    if not take_off.size:
        return stage, events, tries
    t3 = take_off[0]
    stage[t >= t3 - 1e-9] = 3
    release_requests = t[opens[opens > np.searchsorted(t, t3)]] if opens.size else np.empty(0)
    until = release_requests[0] if release_requests.size else np.inf
    carry = take_off[take_off < until]
    t4 = _carry_start(carry, carry_depths)
    if t4 is None and np.isfinite(until):
        t4 = until
    if t4 is not None:
        stage[t >= t4 - 1e-9] = 4
    return stage, events, tries


def _carry_start(moves: np.ndarray, carry_depths: int | None) -> float | None:
    """Stage 4's start among the deliberate moves from the take-off on (``moves[0]`` is the take-off)."""
    if carry_depths is not None and len(moves) >= 2:
        period = moves[1] - moves[0]
        due = moves[0] + carry_depths * period
        near = moves[np.abs(moves - due) < 0.05 * period + 0.5]
        return float(near[0]) if near.size else float(due)
    return float(moves[-1]) if len(moves) >= 2 else None


def _with_release(events: list[dict], t: np.ndarray, columns: Mapping[str, np.ndarray]) -> list[dict]:
    grasps = _rises(columns["payload_attached"])
    if grasps.size:
        falls = _falls(columns["payload_attached"])
        falls = falls[falls > grasps[0]]
        if falls.size:
            events.append({"time_s": float(t[falls[0]]), "kind": "release", "detail": "payload let go"})
    return sorted(events, key=lambda e: e["time_s"])


def _intervals(t: np.ndarray, stage: np.ndarray) -> list[StageInterval]:
    if not len(t):
        return []
    starts = np.flatnonzero(np.r_[True, stage[1:] != stage[:-1]])
    ends = np.r_[starts[1:], len(t) - 1]
    return [StageInterval(int(stage[s]), float(t[s]), float(t[e])) for s, e in zip(starts, ends) if stage[s] != 0]
