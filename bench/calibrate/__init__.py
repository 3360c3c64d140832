"""``bench calibrate``: the shipped procedures over many seeds (a sweep), against the paper's Section 6.

:mod:`.run` runs the sweep and writes the tables; :mod:`.behaviours` measures the behaviours the
paper describes on each run.  What it records (``--record``) is the calibration record of
:mod:`bench.calibration`, which every run reads and which sits below the co-simulation.
"""
