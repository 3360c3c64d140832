"""Node ids and data type ids of the UDrobot bus: the one place they are defined.

Standard DroneCAN (UAVCAN v0) messages keep their standard ids; what DroneCAN
lacks lives in the vendor namespace ``udrobot`` (DSDL files in ``dsdl/udrobot``,
ids 20980-20981 of the vendor range 20000-20999).  A test checks that every id here matches its DSDL definition.
"""
from __future__ import annotations

import enum


class NodeId(enum.IntEnum):
    """Fixed node ids on the bus (1..127; 0 is anonymous)."""

    CONTROLLER = 10   # autopilot board running the controller (the unit under test)
    ESC1 = 21         # thruster ESC of thruster 1 (column 1 of B(alpha), eq. 15), esc_index 0
    ESC2 = 22         # thruster 2, esc_index 1
    ESC3 = 23         # thruster 3, esc_index 2
    ESC4 = 24         # thruster 4, esc_index 3
    GRIPPER = 30      # gripper control board (hardpoint 0)
    AHRS = 40         # IMU / AHRS (ahrs.Solution)
    DEPTH = 41        # depth sensor (air_data.StaticPressure)
    PILOT = 50        # pilot station (udrobot.PilotSetpoint)
    BENCH = 100       # the bench itself (bench-side monitor; sends nothing by default)


ESC_NODES = (NodeId.ESC1, NodeId.ESC2, NodeId.ESC3, NodeId.ESC4)
#: The sensor nodes (a scenario's ``sensor = "ahrs"`` is ``NodeId.AHRS``).
SENSOR_NODES = (NodeId.AHRS, NodeId.DEPTH)
#: Every node the bench can emulate (the restbus), in the order it publishes them.
BENCH_NODES = (NodeId.PILOT, NodeId.DEPTH, NodeId.AHRS, *ESC_NODES, NodeId.GRIPPER)


def node_name(node_id: NodeId) -> str:
    """A node's name as scenario files write it: ``esc1``, ``gripper``, ``ahrs``..."""
    return NodeId(node_id).name.lower()


def node_by_name(name: str) -> NodeId:
    """The inverse of :func:`node_name`."""
    return NodeId[name.upper()]


class DataTypeId(enum.IntEnum):
    """Message data type ids (UAVCAN v0 message ids)."""

    NODE_STATUS = 341                 # uavcan.protocol.NodeStatus
    AHRS_SOLUTION = 1000              # uavcan.equipment.ahrs.Solution
    ACTUATOR_ARRAY_COMMAND = 1010     # uavcan.equipment.actuator.ArrayCommand
    STATIC_PRESSURE = 1028            # uavcan.equipment.air_data.StaticPressure
    ESC_RAW_COMMAND = 1030            # uavcan.equipment.esc.RawCommand
    ESC_STATUS = 1034                 # uavcan.equipment.esc.Status
    HARDPOINT_COMMAND = 1070          # uavcan.equipment.hardpoint.Command
    HARDPOINT_STATUS = 1071           # uavcan.equipment.hardpoint.Status
    # Vendor ids: DroneCAN's vendor range is 20000-20999, and the dronecan package
    # already ships ardupilot/com/cuav/dronecan types at 20000-20790 (20000 is
    # ardupilot.indication.SafetyState); ours sit clear of them at the top.
    PILOT_SETPOINT = 20980            # udrobot.PilotSetpoint (vendor)
    CONTROLLER_STATUS = 20981         # udrobot.ControllerStatus (vendor)


class ServiceTypeId(enum.IntEnum):
    """Service data type ids (UAVCAN v0 services)."""

    GET_NODE_INFO = 1                 # uavcan.protocol.GetNodeInfo: the bench asks the controller before t = 0


#: Full DSDL name of every data type id.
TYPE_NAMES: dict[DataTypeId, str] = {
    DataTypeId.NODE_STATUS: "uavcan.protocol.NodeStatus",
    DataTypeId.AHRS_SOLUTION: "uavcan.equipment.ahrs.Solution",
    DataTypeId.ACTUATOR_ARRAY_COMMAND: "uavcan.equipment.actuator.ArrayCommand",
    DataTypeId.STATIC_PRESSURE: "uavcan.equipment.air_data.StaticPressure",
    DataTypeId.ESC_RAW_COMMAND: "uavcan.equipment.esc.RawCommand",
    DataTypeId.ESC_STATUS: "uavcan.equipment.esc.Status",
    DataTypeId.HARDPOINT_COMMAND: "uavcan.equipment.hardpoint.Command",
    DataTypeId.HARDPOINT_STATUS: "uavcan.equipment.hardpoint.Status",
    DataTypeId.PILOT_SETPOINT: "udrobot.PilotSetpoint",
    DataTypeId.CONTROLLER_STATUS: "udrobot.ControllerStatus",
}

#: Hardpoint id of the gripper in hardpoint.Command / hardpoint.Status.
GRIPPER_HARDPOINT_ID = 0
#: Actuator id of the gripper in actuator.ArrayCommand (ArduPilot servo gripper style).
GRIPPER_ACTUATOR_ID = 0
#: hardpoint.Command.command values.
GRIPPER_RELEASE = 0
GRIPPER_GRIP = 1
#: Full scale of esc.RawCommand (int14): cmd = RAW_COMMAND_FULL_SCALE * unity.
RAW_COMMAND_FULL_SCALE = 8191

#: The controller's cadence besides its one esc.RawCommand per sample (docs/controller.md, "It writes"): the
#: shipped controller's udrobot.ControllerStatus rate (Hz of simulated time, its default ``status_rate_hz``),
#: its hardpoint.Command repeat (s), and every node's uavcan.protocol.NodeStatus period (s).
CONTROLLER_STATUS_RATE_HZ = 10.0
HARDPOINT_REPEAT_S = 1.0
NODE_STATUS_PERIOD_S = 1.0

#: Transfer priorities (0 highest .. 31 lowest), as ArduPilot uses them.
PRIORITY_HIGH = 8      # esc.RawCommand, ahrs.Solution
PRIORITY_MEDIUM = 16   # status messages, setpoints
PRIORITY_LOW = 24      # NodeStatus


def is_answer(transfer) -> bool:
    """The controller's esc.RawCommand (a reassembled transfer): what answers a sensor sample, sent last for it."""
    return transfer.data_type_id == DataTypeId.ESC_RAW_COMMAND and transfer.source_node_id == NodeId.CONTROLLER
