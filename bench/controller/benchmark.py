"""How long the controller takes per sensor sample: ``python -m bench.controller.benchmark``.

Two figures, printed and returned:

- ``core_us``: :meth:`Controller.on_setpoint` + ``on_pressure`` + ``on_ahrs`` per sample;
- ``shell_us``: the same through the process shell with the DroneCAN codec: the three
  inputs encoded to CAN FD frames (the default bus), reassembled, dispatched, and every
  output encoded to frames (no sockets: what the bus costs is the bus benchmark's business).

At 100 Hz samples and the bench's 50x real-time target, a sample may take 200 us.
"""
from __future__ import annotations

import logging
import math
import time

from bench.canbus import codec, ids
from bench.canbus.ids import DataTypeId
from bench.controller.app import ControllerNode
from bench.controller.config import default_config
from bench.controller.core import Controller, Setpoint


class _FramingNode:
    """Stands in for bench.canbus.node.Node: encodes what is published to frames, keeps the count."""

    node_id = int(ids.NodeId.CONTROLLER)
    fd = True                                   # as on the default bus (DroneCAN over CAN FD)

    def __init__(self):
        self.frames = 0

    def publish(self, payload, *, priority=ids.PRIORITY_MEDIUM, transfer_id=0):
        self.frames += len(codec.encode(payload, source_node_id=self.node_id, transfer_id=transfer_id,
                                        priority=priority, fd=self.fd))


def _inputs(k: int, plant) -> list[tuple[int, object]]:
    t_us = k * 10_000
    return [
        (ids.NodeId.PILOT, codec.message(DataTypeId.PILOT_SETPOINT, timestamp={"usec": t_us}, depth=1.0, roll=0.0,
                                         pitch=0.05, yaw=0.3, gripper=0, armed=True)),
        (ids.NodeId.DEPTH, codec.message(DataTypeId.STATIC_PRESSURE, static_pressure=plant["p_atm"]
                                         + plant["rho"] * plant["g"] * (0.9 + 0.01 * math.sin(k / 50)))),
        (ids.NodeId.AHRS, codec.message(DataTypeId.AHRS_SOLUTION, timestamp={"usec": t_us},
                                        orientation_xyzw=[0.01, 0.02, 0.15, 0.99], angular_velocity=[0.01, -0.02, 0.03],
                                        linear_acceleration=[0.1, -0.1, -9.8])),
    ]


def run(samples: int = 3000) -> dict:
    """Time ``samples`` samples of each kind; print and return the figures (us per sample)."""
    logger = logging.getLogger("bench.controller")
    level = logger.level
    logger.setLevel(logging.ERROR)          # the ESCs are absent here: no offline warnings
    try:
        return _run(samples)
    finally:
        logger.setLevel(level)


def _run(samples: int) -> dict:
    config = default_config()
    plant = config.plant
    controller = Controller(config)
    start = time.perf_counter()
    for k in range(samples):
        t = k * 0.01
        controller.on_setpoint(Setpoint(t, 1.0, 0.0, 0.05, 0.3, gripper_close=False, armed=True))
        controller.on_pressure(plant["p_atm"] + plant["rho"] * plant["g"] * (0.9 + 0.01 * math.sin(k / 50)))
        controller.on_ahrs(t, (0.01, 0.02, 0.15, 0.99), (0.01, -0.02, 0.03), (0.1, -0.1, -9.8))
    core_us = (time.perf_counter() - start) / samples * 1e6

    frames = [[frame for source, payload in _inputs(k, plant)
               for frame in codec.encode(payload, source_node_id=source, transfer_id=k % 32, priority=16,
                                         fd=_FramingNode.fd)]
              for k in range(samples)]
    node = _FramingNode()
    shell = ControllerNode(node, Controller(config))
    reassembler = codec.Reassembler()
    start = time.perf_counter()
    for sample in frames:
        for frame in sample:
            transfer = reassembler.feed(frame)
            if transfer is not None:
                shell.handle(transfer)
    shell_us = (time.perf_counter() - start) / samples * 1e6
    result = {"samples": samples, "core_us": core_us, "shell_us": shell_us,
              "frames_out_per_sample": node.frames / samples}
    print(f"controller core : {core_us:7.1f} us per sample")
    print(f"controller shell: {shell_us:7.1f} us per sample (decode 3 messages, encode "
          f"{result['frames_out_per_sample']:.2f} frames out); budget at 50x real time: 200 us")
    return result


if __name__ == "__main__":
    run()
