"""Emulated restbus nodes of the bench: pure models on simulated time (see :mod:`bench.devices.base`).

- :mod:`bench.devices.esc`            ``EscModel`` (T200 thruster ESC), ``RealEsc`` (a real ESC: its esc.Status,
                                      checked esc_index, health, silence)
- :mod:`bench.devices.gripper`        ``GripperModel``
- :mod:`bench.devices.sensors`        ``ImuAhrsModel``, ``DepthSensorModel`` (``Sensor``: mode and bias)
- :mod:`bench.devices.pilot_station`  ``PilotStation`` (udrobot.PilotSetpoint)

The pool's effects on the sensors (``[pool.*]``) are :mod:`bench.pool.sensing`.

A new device: one module here (a :class:`~bench.devices.base.Device` with its ``accepts``
and fault hooks), its ``NodeId`` in :mod:`bench.canbus.ids` (and ``BENCH_NODES``), and its
builder in :data:`bench.cosim.restbus.BUILDERS`.
"""
