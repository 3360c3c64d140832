"""Recorded runs: a CAN log of the bus read back as a run the bench can judge, replay (:mod:`.replay`), identify
(:mod:`.identify`) and compare.

``read_log(path, nodes=NodeMap.default())`` -> :class:`RecordedRun` (:mod:`.log`); the roles' node ids
(:mod:`.nodes`); the message kinds used (:mod:`.kinds`); the telemetry columns held at the AHRS samples
(:mod:`.hold`); the stages found (:mod:`.stages`).
"""
from .log import LogError, read_log
from .nodes import ROLES, NodeMap, NodesError
from .run import LOG_COLUMNS, Gap, ReadStats, RecordedRun, Series

__all__ = ["LOG_COLUMNS", "Gap", "LogError", "NodeMap", "NodesError", "ROLES", "ReadStats", "RecordedRun", "Series",
           "read_log"]
