"""The pool calibration: the simulated procedures against the paper's Section 6 (``bench calibrate``)."""
