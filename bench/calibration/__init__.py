"""The calibration record and the paper's numbers: what every run reads to say what its RMS bounds are worth.

:mod:`.paper` holds the paper's Section 6 (the one source of its numbers), :mod:`.trust` reads the
shipped record (``shipped.json``) and annotates a run's bounds.  The command that measures and
writes the record is :mod:`bench.calibrate`.
"""
