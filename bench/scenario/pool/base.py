"""The base of every ``[pool.<name>]`` model declaration."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..schema import rule


@dataclass(frozen=True, kw_only=True)
class PoolModel:
    """``enabled`` switches the model off; ``source`` says where its numbers come from (required when enabled)."""

    enabled: bool = field(default=True, metadata=rule(bool, doc="false: the model is declared but off"))
    source: str = field(default="", metadata=rule(str, doc=(
        'where the numbers come from: a sentence of the paper, a datasheet, or "assumed: ..."')))
