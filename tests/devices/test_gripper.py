"""The emulated gripper: actuation time, both command messages, hardpoint.Status, fault seams."""
from __future__ import annotations

import pytest

from bench import params
from bench.canbus import codec, ids
from bench.canbus.ids import DataTypeId
from bench.devices.gripper import GripperModel

GRIPPER = params.load().values("gripper")
T_ACT = GRIPPER["actuation_time"]


def hardpoint(command: int, hardpoint_id: int = ids.GRIPPER_HARDPOINT_ID) -> codec.Transfer:
    payload = codec.message(DataTypeId.HARDPOINT_COMMAND, hardpoint_id=hardpoint_id, command=command)
    return codec.Transfer(DataTypeId.HARDPOINT_COMMAND, ids.NodeId.CONTROLLER, 0, 16, payload)


def actuator(value: float, actuator_id: int = ids.GRIPPER_ACTUATOR_ID) -> codec.Transfer:
    payload = codec.message(DataTypeId.ACTUATOR_ARRAY_COMMAND,
                            commands=[{"actuator_id": 7, "command_value": -1.0},
                                      {"actuator_id": actuator_id, "command_value": value}])
    return codec.Transfer(DataTypeId.ACTUATOR_ARRAY_COMMAND, ids.NodeId.CONTROLLER, 0, 16, payload)


def advance(gripper: GripperModel, t0: float, duration: float, h: float = 0.01) -> float:
    steps = int(round(duration / h))
    for k in range(steps):
        gripper.step(t0 + k * h, h)
    return t0 + steps * h


def test_closes_and_opens_in_the_actuation_time():
    gripper = GripperModel(GRIPPER)
    assert gripper.open and not gripper.closed
    assert gripper.handle(hardpoint(ids.GRIPPER_GRIP), 0.0)
    t = advance(gripper, 0.0, T_ACT / 2)
    assert gripper.position == pytest.approx(0.5) and not gripper.closed
    t = advance(gripper, t, T_ACT / 2 - 0.01)
    assert not gripper.closed
    t = advance(gripper, t, 0.01)
    assert gripper.closed
    assert gripper.handle(hardpoint(ids.GRIPPER_RELEASE), t)
    t = advance(gripper, t, T_ACT * 0.25)
    assert gripper.position == pytest.approx(0.75)
    advance(gripper, t, T_ACT)
    assert gripper.open and gripper.position == 0.0


def test_actuation_time_comes_from_the_parameters():
    slow = GripperModel({"actuation_time": 2 * T_ACT})
    slow.grip()
    advance(slow, 0.0, T_ACT)
    assert slow.position == pytest.approx(0.5)
    with pytest.raises(ValueError, match="actuation_time"):
        GripperModel({"actuation_time": 0.0})


def test_array_command_as_ardupilot_servo_gripper():
    gripper = GripperModel(GRIPPER)
    assert gripper.handle(actuator(1.0), 0.0) and gripper.target == 1.0
    assert gripper.handle(actuator(0.2), 0.0) and gripper.target == 0.0
    assert not gripper.handle(actuator(1.0, actuator_id=3), 0.0) and gripper.target == 0.0


def test_other_hardpoints_and_messages_are_ignored():
    gripper = GripperModel(GRIPPER)
    assert not gripper.handle(hardpoint(ids.GRIPPER_GRIP, hardpoint_id=5), 0.0)
    status = codec.Transfer(DataTypeId.NODE_STATUS, 10, 0, 24, codec.message(DataTypeId.NODE_STATUS))
    assert not gripper.handle(status, 0.0)
    assert gripper.target == 0.0


def test_status_reports_state_and_held_weight():
    gripper = GripperModel(GRIPPER)
    gripper.held_weight_N = 4.5
    status = gripper.status()
    assert (status.hardpoint_id, status.status, status.payload_weight) == (ids.GRIPPER_HARDPOINT_ID,
                                                                           ids.GRIPPER_RELEASE, 0.0)
    gripper.grip()
    advance(gripper, 0.0, T_ACT)
    status = gripper.status()
    assert (status.status, status.payload_weight) == (ids.GRIPPER_GRIP, 4.5)


def test_fault_seams():
    gripper = GripperModel(GRIPPER)
    gripper.fail_to_close = True
    gripper.handle(hardpoint(ids.GRIPPER_GRIP), 0.0)
    advance(gripper, 0.0, T_ACT)
    assert gripper.open
    gripper.fail_to_close = False
    gripper.handle(hardpoint(ids.GRIPPER_GRIP), 1.0)
    advance(gripper, 1.0, T_ACT)
    assert gripper.closed
    gripper.open_spontaneously()
    advance(gripper, 2.0, T_ACT)
    assert gripper.open


def test_messages_on_simulated_time():
    gripper = GripperModel(GRIPPER, status_rate_hz=10.0)
    kinds = []
    for k in range(200):                                                    # 2 s
        gripper.step(k * 0.01, 0.01)
        kinds += [codec.get_dronecan_data_type(m.payload).default_dtid for m in gripper.messages(k * 0.01)]
    assert kinds.count(DataTypeId.HARDPOINT_STATUS) == 20
    assert kinds.count(DataTypeId.NODE_STATUS) == 2
    assert gripper.node_id == ids.NodeId.GRIPPER
