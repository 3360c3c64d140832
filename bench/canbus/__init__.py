"""The DroneCAN (UAVCAN v0) bus between the controller and the bench.

- :mod:`bench.canbus.ids`      node ids and data type ids (the one place they are defined)
- :mod:`bench.canbus.bus`      ``BusSpec`` (bus as text) and ``open_bus`` (python-can; local-only default)
- :mod:`bench.canbus.messages` DSDL types incl. the vendor namespace ``udrobot``, ``message(...)``
- :mod:`bench.canbus.codec`    frames <-> transfers (``encode``, ``Reassembler``, ``Transfer``)
- :mod:`bench.canbus.node`     ``Node``, ``NodeStatusClock``, ``NodeMonitor``
- :mod:`bench.canbus.log`      CAN logs on simulated time, ``bench decode``
- :mod:`bench.canbus.attitude` the quaternion convention of ahrs.Solution

Nothing is imported here, so ``bench.canbus.ids`` stays cheap to import.
"""
