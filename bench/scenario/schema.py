"""Declarative validation of a scenario's TOML tables into frozen dataclasses.

A section of a scenario is a frozen dataclass whose fields carry their rule in
``field(metadata=rule(...))``: the type, the unit, the allowed range.  The generic
machinery is :mod:`bench.tables` (shared with the controller's configuration); here it
raises a :class:`ScenarioError` naming the file, the key and what was expected.
"""
from __future__ import annotations

import dataclasses
from dataclasses import field
from pathlib import Path
from typing import Any, Callable

from .. import tables
from ..tables import Rule, TableError, rule


class ScenarioError(TableError):
    """A scenario file is malformed: names the file, the key and what was expected."""

    def __init__(self, path: Path | str, key: str, expected: str, got: Any = dataclasses.MISSING):
        super().__init__(path, key, expected, got)


def check_value(value: Any, r: Rule, path: Path | str, key: str) -> Any:
    """Return ``value`` converted to the rule's type, or raise ScenarioError."""
    return tables.check_value(value, r, path, key, ScenarioError)


def parse(cls: type, table: Any, path: Path | str, where: str, **extra: Any) -> Any:
    """Build the frozen dataclass ``cls`` from a TOML table, checking every key.

    ``where`` is the key prefix for messages (e.g. ``"[object]"``); ``extra`` are
    values supplied by the caller rather than the file (nested sections).
    """
    return tables.parse(cls, table, path, where, error=ScenarioError, values=extra)


def parse_list(cls: type, items: Any, path: Path | str, where: str, build: Callable[..., Any] | None = None) -> tuple:
    """Parse an array of tables (``[[bounds]]``) into a tuple of ``cls``."""
    return tables.parse_list(cls, items, path, where, build, error=ScenarioError)


__all__ = ["Rule", "ScenarioError", "check_value", "field", "parse", "parse_list", "rule"]
