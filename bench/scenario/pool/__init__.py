"""The ``[pool.*]`` sections of a scenario: what makes the simulated pool a pool.

Each model of the pool (a disturbance, a mass property that changes with the
grasp, a sensor effect) is one table ``[pool.<name>]`` declared here as a frozen
dataclass derived from :class:`PoolModel`: its parameters carry their unit in
their name and in their rule, and every model carries

- ``enabled`` (default true): switch it off without deleting it;
- ``source``: where its numbers come from (a sentence of the paper, a datasheet,
  or "assumed: ..."); required, so no unexplained number enters a verdict.

``[scenario].profile`` chooses the set: ``"pool"`` (default) uses the models the
scenario declares; ``"ideal"`` switches every ``[pool.*]`` model off, for
controller regression tests.  The runtime models live in :mod:`bench.pool`; this
package only declares and validates (the scenario layer imports nothing that runs).

The declarations are grouped by what they act on: :mod:`.water` (forces and
torques on the hull, the payload, the power) and :mod:`.sensing` (what the
sensors report).  A new model is one dataclass in one of them, added to that
module's ``MODELS``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from ..schema import ScenarioError, parse, rule
from . import sensing, water
from .base import PoolModel

#: Every ``[pool.<name>]`` table: name -> its dataclass.
MODELS: Mapping[str, type[PoolModel]] = MappingProxyType({**water.MODELS, **sensing.MODELS})

PROFILES = ("pool", "ideal")


@dataclass(frozen=True)
class Pool:
    """The validated ``[pool.*]`` tables and the profile; :meth:`get` gives a model that is on, else None."""

    profile: str = "pool"
    models: Mapping[str, PoolModel] = field(default_factory=lambda: MappingProxyType({}))

    def get(self, name: str) -> PoolModel | None:
        """The model ``[pool.<name>]`` if the scenario declares it, it is enabled and the profile is "pool"."""
        if name not in MODELS:
            raise KeyError(f"unknown pool model {name!r}; expected one of {', '.join(sorted(MODELS))}")
        model = self.models.get(name)
        if self.profile != "pool" or model is None or not model.enabled:
            return None
        return model

    def active(self) -> dict[str, PoolModel]:
        """Every model that acts in this run, by name (what the run record lists)."""
        return {name: m for name in sorted(self.models) if (m := self.get(name)) is not None}


def parse_pool(table: Any, path: Path | str, profile: str) -> Pool:
    """Validate the ``[pool]`` table (its sub-tables are the models) for ``profile``."""
    if not isinstance(table, Mapping):
        raise ScenarioError(path, "[pool]", "a table of models [pool.<name>]", table)
    models = {}
    for name, sub in table.items():
        cls = MODELS.get(name)
        if cls is None:
            raise ScenarioError(path, f"[pool.{name}]",
                                "one of the models " + ", ".join(f"[pool.{n}]" for n in sorted(MODELS))
                                + " (unknown model)")
        model = parse(cls, sub, path, f"[pool.{name}]")
        if model.enabled and not model.source.strip():
            raise ScenarioError(path, f"[pool.{name}].source",
                                'where the numbers come from: a sentence of the paper, a datasheet, or "assumed: ..."'
                                " (missing key)")
        models[name] = model
    return Pool(profile=profile, models=MappingProxyType(models))


__all__ = ["MODELS", "PROFILES", "Pool", "PoolModel", "parse_pool", "rule"]
