"""Before t = 0: wait until the controller is on the bus, as the contract (docs/controller.md) says.

The bench waits (wall clock, ``[run].startup_timeout_s``) for the controller's
uavcan.protocol.NodeStatus: every DroneCAN node sends it from its start, and
the contract (docs/controller.md) asks for it before the first sample.  Then
it asks the controller what it is (uavcan.protocol.GetNodeInfo, from node
``ids.NodeId.BENCH``) for ``versions.controller`` in summary.json; a controller
that does not answer within ``info_wait_s`` stays "unknown".
"""
from __future__ import annotations

import time
from typing import Callable

import dronecan

from ..canbus import codec, ids
from ..errors import RunAborted
from .lockstep import Process

#: How long the bench waits for the controller's GetNodeInfo response (s, wall clock).
INFO_WAIT_S = 1.0


def is_controller_status(transfer: codec.Transfer) -> bool:
    return (transfer.data_type_id == ids.DataTypeId.NODE_STATUS and transfer.request is None
            and transfer.source_node_id == ids.NodeId.CONTROLLER)


def await_controller(port, deliver: Callable[[codec.Transfer, float], object], controller: Process | None,
                     timeout_s: float) -> None:
    """Block until the controller's NodeStatus; what arrives before it goes to ``deliver(transfer, 0.0)``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        transfer = port.receive(0.1)
        if transfer is not None:
            deliver(transfer, 0.0)
            if is_controller_status(transfer):
                return
        if controller is not None and controller.exit_code() is not None:
            raise RunAborted(f"the controller exited with status {controller.exit_code()} before the run "
                             f"started (see controller.log)")
    raise RunAborted(f"no controller (node {int(ids.NodeId.CONTROLLER)}) on the bus within {timeout_s:g} s "
                     f"(no NodeStatus)")


def ask_node_info(port, deliver: Callable[[codec.Transfer, float], object], wait_s: float = INFO_WAIT_S) -> str | None:
    """Ask the controller for its uavcan.protocol.GetNodeInfo: ``"name major.minor"``, or None without an answer."""
    request = dronecan.uavcan.protocol.GetNodeInfo.Request()
    port.request(ids.NodeId.BENCH, ids.NodeId.CONTROLLER, request, ids.PRIORITY_LOW)
    deadline = time.monotonic() + wait_s
    while (remaining := deadline - time.monotonic()) > 0:
        transfer = port.receive(min(remaining, 0.1))
        if transfer is None:
            continue
        if transfer.request is False and transfer.data_type_id == ids.ServiceTypeId.GET_NODE_INFO \
                and transfer.source_node_id == ids.NodeId.CONTROLLER and transfer.dest_node_id == ids.NodeId.BENCH:
            info = transfer.payload
            name = bytes(info.name).decode("utf-8", "replace") if not isinstance(info.name, str) else info.name
            return f"{name} {info.software_version.major}.{info.software_version.minor}"
        deliver(transfer, 0.0)
    return None
