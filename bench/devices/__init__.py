"""Emulated restbus nodes of the bench: pure models on simulated time (see :mod:`bench.devices.base`).

- :mod:`bench.devices.esc`      ``EscModel`` (T200 thruster ESC), ``EscTelemetry`` (real-ESC mode)
- :mod:`bench.devices.gripper`  ``GripperModel``
- :mod:`bench.devices.sensors`  ``ImuAhrsModel``, ``DepthSensorModel``
"""
