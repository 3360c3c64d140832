"""Before t = 0: wait until the controller is on the bus, as the README and the contract say.

The bench waits (wall clock, ``[run].startup_timeout_s``) for the controller's
uavcan.protocol.NodeStatus: every DroneCAN node sends it from its start, and
the contract (docs/controller.md) asks for it before the first sample.
"""
from __future__ import annotations

import time
from typing import Callable

from ..canbus import codec, ids
from .lockstep import Process, RunAborted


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
