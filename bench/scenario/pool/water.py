"""``[pool.*]`` models that act on the hull, the payload and the power: forces, torques, mass, voltage.

Runtime: :mod:`bench.pool`.  Every parameter's name ends in its unit.
"""
from __future__ import annotations

from types import MappingProxyType
from typing import Mapping

from .base import PoolModel

#: name -> declaration, for :data:`bench.scenario.pool.MODELS`
MODELS: Mapping[str, type[PoolModel]] = MappingProxyType({})
