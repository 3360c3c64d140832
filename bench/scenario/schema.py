"""Declarative validation of TOML tables into frozen dataclasses.

A section of a scenario is a frozen dataclass whose fields carry their rule in
``field(metadata=rule(...))``: the type, the unit, the allowed range.  One generic
function, :func:`parse`, turns a TOML table into that dataclass or raises a
:class:`ScenarioError` naming the file, the key and what was expected.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from ..errors import BadInput


class ScenarioError(BadInput, ValueError):
    """A scenario file is malformed: names the file, the key and what was expected."""

    def __init__(self, path: Path | str, key: str, expected: str, got: Any = dataclasses.MISSING):
        self.path, self.key, self.expected = str(path), key, expected
        text = f"{path}: {key}: expected {expected}"
        if got is not dataclasses.MISSING:
            text += f", got {got!r}"
        super().__init__(text)


@dataclass(frozen=True)
class Rule:
    """What one key must hold: ``kind`` is float, int, bool, str, "vector" or "list"."""

    kind: Any
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    length: int | None = None          # for vectors
    choices: tuple[str, ...] = ()      # for strings
    doc: str = ""

    def describe(self) -> str:
        kind = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(self.kind)
        if self.kind == "vector":
            kind = f"a list of {self.length} numbers"
        elif self.kind == "list":
            kind = "a list of numbers"
        parts = [kind]
        if self.minimum is not None:
            parts.append(f"{'>' if self.exclusive_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"<= {self.maximum:g}")
        if self.choices:
            parts.append("one of " + ", ".join(repr(c) for c in self.choices))
        text = " ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text


def rule(kind: Any, unit: str = "", **kwargs: Any) -> dict[str, Rule]:
    """Metadata for a dataclass field: ``field(default=..., metadata=rule(float, "m", minimum=0))``."""
    return {"rule": Rule(kind, unit, **kwargs)}


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_value(value: Any, r: Rule, path: Path | str, key: str) -> Any:
    """Return ``value`` converted to the rule's type, or raise ScenarioError."""
    if r.kind is float:
        if not _number(value):
            raise ScenarioError(path, key, r.describe(), value)
        value = float(value)
        _check_range(value, r, path, key)
    elif r.kind is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ScenarioError(path, key, r.describe(), value)
        _check_range(value, r, path, key)
    elif r.kind is bool:
        if not isinstance(value, bool):
            raise ScenarioError(path, key, r.describe(), value)
    elif r.kind is str:
        if not isinstance(value, str) or (r.choices and value not in r.choices):
            raise ScenarioError(path, key, r.describe(), value)
    elif r.kind in ("vector", "list"):
        if not isinstance(value, list) or not all(_number(v) for v in value):
            raise ScenarioError(path, key, r.describe(), value)
        if r.length is not None and len(value) != r.length:
            raise ScenarioError(path, key, r.describe(), value)
        for i, v in enumerate(value):
            _check_range(float(v), r, path, f"{key}[{i}]")
        value = tuple(float(v) for v in value)
    else:  # pragma: no cover - a programming error in a section declaration
        raise TypeError(f"unknown rule kind {r.kind!r}")
    return value


def _check_range(value: float, r: Rule, path: Path | str, key: str) -> None:
    low_ok = r.minimum is None or (value > r.minimum if r.exclusive_minimum else value >= r.minimum)
    high_ok = r.maximum is None or value <= r.maximum
    if not (low_ok and high_ok):
        raise ScenarioError(path, key, r.describe(), value)


def parse(cls: type, table: Any, path: Path | str, where: str, **extra: Any) -> Any:
    """Build the frozen dataclass ``cls`` from a TOML table, checking every key.

    ``where`` is the key prefix for messages (e.g. ``"[object]"``); ``extra`` are
    values supplied by the caller rather than the file (nested sections).
    """
    if not isinstance(table, Mapping):
        raise ScenarioError(path, where, "a table", table)
    fields = {f.name: f for f in dataclasses.fields(cls) if "rule" in f.metadata}
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise ScenarioError(path, f"{where}.{unknown[0]}",
                            "one of the keys " + ", ".join(sorted(fields)) + " (unknown key)")
    values: dict[str, Any] = dict(extra)
    for name, f in fields.items():
        key = f"{where}.{name}"
        if name in table:
            values[name] = check_value(table[name], f.metadata["rule"], path, key)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ScenarioError(path, key, f.metadata["rule"].describe() + " (missing key)")
    return cls(**values)


def parse_list(cls: type, items: Any, path: Path | str, where: str, build: Callable[..., Any] | None = None) -> tuple:
    """Parse an array of tables (``[[bounds]]``) into a tuple of ``cls``."""
    if items is None:
        return ()
    if not isinstance(items, list):
        raise ScenarioError(path, where, "an array of tables ([[...]])", items)
    make = build or (lambda table, key: parse(cls, table, path, key))
    return tuple(make(item, f"{where}[{i}]") for i, item in enumerate(items))


__all__ = ["Rule", "ScenarioError", "check_value", "field", "parse", "parse_list", "rule"]
