"""The DroneCAN (UAVCAN v0) bus between the controller and the bench.

- :mod:`bench.canbus.ids`      node ids and data type ids (the one place they are defined)
- :mod:`bench.canbus.bus`      ``BusSpec`` (bus as text) and ``open_bus`` (python-can; local-only default)
- :mod:`bench.canbus.messages` DSDL types incl. the vendor namespace ``udrobot``, dronecan's casts
- :mod:`bench.canbus.compiled` each DSDL type as a plain-Python record (``message(...)``), packed on ints
- :mod:`bench.canbus.payload`  the bit layout and the code it generates, ``payload_bytes``
- :mod:`bench.canbus.codec`    frames <-> transfers (``encode``, ``Reassembler``, ``Transfer``), classic and CAN FD
- :mod:`bench.canbus.node`     ``Node``, ``NodeStatusClock``, ``NodeMonitor``
- :mod:`bench.canbus.wait`     receive for the lockstep hand-overs (blocking; a poll first on request)
- :mod:`bench.canbus.log`      CAN logs on simulated time, ``bench decode``
- :mod:`bench.canbus.attitude` the quaternion convention of ahrs.Solution

Nothing is imported here, so ``bench.canbus.ids`` stays cheap to import.
"""
