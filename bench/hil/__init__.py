"""Hardware in the loop: what stands between the bench and real DroneCAN hardware.

- :mod:`bench.hil.esc_standin`: a separate process that behaves like four DroneCAN ESCs on
  the wall clock (its own python-can and stock dronecan code, not the bench's emulator), to
  try real-ESC mode and to test it without hardware.
"""
