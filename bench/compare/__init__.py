"""``bench compare LOG``: the bench flies a recorded run's setpoints over seeds and sets itself beside the log.

:mod:`.run` reads the log, judges it, flies the procedure with the log pilot (``[pilot] kind = "log"``)
through the sweep machinery and writes ``compare.json``; :mod:`.report` draws the overlays and writes
report.html; :mod:`.example` makes the shipped example log (examples/ball-pool).
"""
from .run import AXES, BAND, CompareOptions, CompareOutcome, compare_log, stage_rmse, table

__all__ = ["AXES", "BAND", "CompareOptions", "CompareOutcome", "compare_log", "stage_rmse", "table"]
