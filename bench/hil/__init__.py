"""Hardware in the loop: what stands between the bench and real DroneCAN hardware.

- :mod:`bench.hil.esc_standin`: a separate process that behaves like four DroneCAN ESCs on
  the wall clock (its own python-can and stock dronecan code, not the bench's emulator), to
  try real-ESC mode and to test it without hardware.
- :mod:`bench.hil.watch`: real-time runs: absolute-deadline pacing with its jitter, the watch on
  real ESCs (silence, health) and on the controller, the start-up wait for the real ESCs.
- :mod:`bench.hil.esc_check`: ``bench esc-check``, real ESCs swept through a command profile.
"""
