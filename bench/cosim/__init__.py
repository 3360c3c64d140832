"""One run of one scenario: the lockstep exchange with the controller on simulated time, and the run's lifecycle.

The exchange: :mod:`.master` (the loop), :mod:`.clock` (the one simulated clock), :mod:`.exchange`
(lockstep, ahead, real time), :mod:`.lockstep` (the answers owed and the wait), :mod:`.port` (the
bench's end of the bus), :mod:`.restbus` (the emulated nodes), :mod:`.injector` (faults),
:mod:`.world` (grasp and release).  The lifecycle: :mod:`.runner` (``bench run``: start to
verdict), :mod:`.startup`, :mod:`.process` (the controller process), :mod:`.recorder`
(telemetry.csv), :mod:`.verdict` (bounds, summary.json), :mod:`.progress`.  The pilot is
:mod:`bench.pilot`, the pool and the object :mod:`bench.pool`.
"""
