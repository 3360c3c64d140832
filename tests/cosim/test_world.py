"""The world over a step: the closed gripper catches the object within reach, the opened one lets it go."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from bench.cosim.world import World
from bench.events import EventLog
from bench.fmu import INDEX, OUTPUTS
from bench.pool.object import GraspObject
from bench.scenario.loader import Object


class Recorder:
    """The parts the world tells: the plant's payload, the pool's hold and release."""

    def __init__(self):
        self.payloads, self.pool = [], []

    def set_payload(self, payload):
        self.payloads.append(payload)

    def hold(self, obj, y):
        self.pool.append("hold")

    def release(self):
        self.pool.append("release")


def outputs(gripper_xyz, xy=(0.0, 0.0)) -> list[float]:
    y = [0.0] * len(OUTPUTS)
    y[INDEX["x"]], y[INDEX["y"]] = xy
    y[INDEX["gripper_x"]], y[INDEX["gripper_y"]], y[INDEX["gripper_z"]] = gripper_xyz
    return y


def world():
    obj = GraspObject(Object(name="ball", mass_kg=0.121, volume_m3=0.000112, x_m=0.2, y_m=0.1, height_m=0.06,
                             capture_radius_m=0.05), floor_depth_m=1.8, rho_kg_m3=998.0, g_mps2=9.81)
    gripper = SimpleNamespace(closed=False, open_enough=True, held_weight_N=0.0)
    parts = Recorder()
    events = EventLog()
    w = World(obj, gripper, (0.0, 0.0, 0.25), parts, parts, SimpleNamespace(try_number=2), events, 0.01)
    return w, gripper, parts, events


def test_the_closed_gripper_catches_the_object_within_reach_and_the_opened_one_lets_it_go():
    w, gripper, parts, events = world()
    w.step(1.0, outputs((0.2, 0.1, 1.77)))                    # open over the ball: nothing
    assert not w.obj.held and len(events) == 0 and parts.payloads == []
    gripper.closed, gripper.open_enough = True, False
    w.step(2.0, outputs((0.2 + 0.06, 0.1, 1.77)))             # closed out of reach: a miss
    assert not w.obj.held and len(events) == 0
    w.step(3.0, outputs((0.2, 0.1, 1.77)))
    assert w.obj.held and parts.pool == ["hold"] and parts.payloads[-1].mass_kg == 0.121
    assert gripper.held_weight_N == pytest.approx(w.obj.net_weight_N)
    gripper.closed, gripper.open_enough = False, True
    w.step(4.0, outputs((0.5, 0.1, 1.0), xy=(0.5, 0.1)))
    assert not w.obj.held and parts.pool == ["hold", "release"] and parts.payloads[-1] is None
    assert gripper.held_weight_N == 0.0
    assert [e.as_dict() for e in events] == [{"time_s": 3.0, "kind": "grasp", "detail": "try 2"},
                                              {"time_s": 4.0, "kind": "release", "detail": "at x=0.50 y=0.10"}]
