"""Talking to a controller process from a test: its sensor samples, sent as their owners."""
from __future__ import annotations

import time

from bench import params
from bench.canbus import codec, ids
from bench.canbus.ids import DataTypeId
from bench.canbus.node import Node

PLANT = params.load().values("plant")


def sample_messages(t_s, depth=0.8):
    usec = round(t_s * 1e6)
    return [
        codec.message(DataTypeId.PILOT_SETPOINT, timestamp={"usec": usec}, depth=1.0, roll=0.0, pitch=0.0, yaw=0.0,
                      gripper=1, armed=True),
        codec.message(DataTypeId.STATIC_PRESSURE,
                      static_pressure=PLANT["p_atm"] + PLANT["rho"] * PLANT["g"] * (depth + PLANT["sensor_z"])),
        codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": usec}, orientation_xyzw=[0, 0, 0, 1],
                      angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, -PLANT["g"]]),
    ]


def collect(node, seconds):
    out, end = [], time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        transfer = node.receive(left)
        if transfer is not None:
            out.append(transfer)
    return out


OWNER = {DataTypeId.PILOT_SETPOINT: ids.NodeId.PILOT, DataTypeId.STATIC_PRESSURE: ids.NodeId.DEPTH,
         DataTypeId.AHRS_SOLUTION: ids.NodeId.AHRS}


def publish_as_owner(node: Node, payload, transfer_id: int) -> None:
    """Send a message as the node that owns it (the controller ignores sensors from other nodes)."""
    dtid = codec.get_dronecan_data_type(payload).default_dtid
    for frame in codec.encode(payload, source_node_id=OWNER[dtid], transfer_id=transfer_id % 32, priority=16):
        node.bus.send(frame)
