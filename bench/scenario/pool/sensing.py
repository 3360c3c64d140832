"""``[pool.*]`` models of what the sensors report: attitude noise and vibration, pressure errors, latency.

Runtime: :mod:`bench.pool` / :mod:`bench.devices.sensors`.  Every parameter's name ends in its unit.
"""
from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

from .base import PoolModel

#: name -> declaration, for :data:`bench.scenario.pool.MODELS`
MODELS: Mapping[str, type[PoolModel]] = MappingProxyType({})
