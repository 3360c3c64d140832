"""TOML tables into frozen dataclasses, checked key by key: the one validator of the bench's input files.

A table's keys are the fields of a dataclass, each with a :class:`Rule` (the type, the unit,
the allowed range): in the field's metadata (``field(default=..., metadata=rule(float, "m",
minimum=0))``, as the scenario sections do), or given to :func:`parse` as ``rules`` (the
controller's configuration, whose rules come from its fields' annotations with
:func:`rules_from_hints` and its ranges).  :func:`parse` turns a table into that dataclass
or raises a :class:`TableError` naming the file (or the option that set the key), the key and
what was expected; each input kind has its subclass (``bench.scenario.schema.ScenarioError``,
``bench.controller.config.ConfigError``), passed as ``error``.

This module imports nothing of the bench but its error root, so that the scenario loader and
the controller (which never import each other) share it.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from .errors import BadInput

#: The strings a key of an optional value (``float | None``) takes for "none" (from --set, or "").
NONE_WORDS = ("none", "off", "")


class TableError(BadInput, ValueError):
    """A key of a TOML table holds what it may not: ``"{path}: {key}: expected {expected}, got {got!r}"``.

    ``path`` is the file (or the option, ``--set ...``) the key came from.  With ``path`` alone, the
    whole message of an error about the file rather than a key (it cannot be read)."""

    def __init__(self, path: Path | str, key: str = "", expected: str = "", got: Any = dataclasses.MISSING):
        self.path, self.key, self.expected = str(path), key, expected
        text = f"{path}: {key}: expected {expected}" if key else str(path)
        if got is not dataclasses.MISSING:
            text += f", got {got!r}"
        super().__init__(text)


@dataclass(frozen=True)
class Rule:
    """What one key must hold: ``kind`` is float, int, bool, str, "vector" or "list"; ``optional``:
    one of :data:`NONE_WORDS` gives None."""

    kind: Any
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    length: int | None = None          # for vectors
    choices: tuple[str, ...] = ()      # for strings
    doc: str = ""
    optional: bool = False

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
        if self.optional:
            parts.append("or none")
        text = " ".join(parts)
        return f"{text} ({self.unit})" if self.unit else text


def rule(kind: Any, unit: str = "", **kwargs: Any) -> dict[str, Rule]:
    """Metadata for a dataclass field: ``field(default=..., metadata=rule(float, "m", minimum=0))``."""
    return {"rule": Rule(kind, unit, **kwargs)}


def rules_from_hints(cls: type, skip: tuple[str, ...] = (), **ranges: Mapping[str, Any]) -> dict[str, Rule]:
    """A :class:`Rule` for every field of the dataclass ``cls`` but ``skip``, of its annotated type
    (float, int, bool, str, or one of them ``| None``: optional), with the unit and range of
    ``ranges[name]`` (``omega_b={"unit": "rad/s", "minimum": 0.0, "exclusive_minimum": True}``)."""
    hints = typing.get_type_hints(cls)
    rules = {}
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        kind, args = hints[f.name], typing.get_args(hints[f.name])
        optional = typing.get_origin(kind) in (typing.Union, types.UnionType) and type(None) in args
        if optional:
            kind = next(a for a in args if a is not type(None))
        if kind not in (float, int, bool, str):
            raise TypeError(f"{cls.__name__}.{f.name}: no rule for a field of type {hints[f.name]}")
        rules[f.name] = Rule(kind, optional=optional, **ranges.get(f.name, {}))
    if set(ranges) - set(rules):
        raise TypeError(f"{cls.__name__}: ranges for fields it lacks: {sorted(set(ranges) - set(rules))}")
    return rules


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_value(value: Any, r: Rule, path: Path | str, key: str, error: type[TableError] = TableError) -> Any:
    """Return ``value`` converted to the rule's type, or raise ``error`` (a :class:`TableError`)."""
    if r.optional and (value is None or (isinstance(value, str) and value.lower() in NONE_WORDS)):
        return None
    if r.kind is float:
        if not _number(value):
            raise error(path, key, r.describe(), value)
        value = float(value)
        _check_range(value, r, path, key, error)
    elif r.kind is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise error(path, key, r.describe(), value)
        _check_range(value, r, path, key, error)
    elif r.kind is bool:
        if not isinstance(value, bool):
            raise error(path, key, r.describe(), value)
    elif r.kind is str:
        if not isinstance(value, str) or (r.choices and value not in r.choices):
            raise error(path, key, r.describe(), value)
    elif r.kind in ("vector", "list"):
        if not isinstance(value, list) or not all(_number(v) for v in value):
            raise error(path, key, r.describe(), value)
        if r.length is not None and len(value) != r.length:
            raise error(path, key, r.describe(), value)
        for i, v in enumerate(value):
            _check_range(float(v), r, path, f"{key}[{i}]", error)
        value = tuple(float(v) for v in value)
    else:  # pragma: no cover - a programming error in a section declaration
        raise TypeError(f"unknown rule kind {r.kind!r}")
    return value


def _check_range(value: float, r: Rule, path: Path | str, key: str, error: type[TableError]) -> None:
    low_ok = r.minimum is None or (value > r.minimum if r.exclusive_minimum else value >= r.minimum)
    high_ok = r.maximum is None or value <= r.maximum
    if not (low_ok and high_ok):
        raise error(path, key, r.describe(), value)


def parse(cls: type, table: Any, path: Path | str, where: str, *, error: type[TableError] = TableError,
          rules: Mapping[str, Rule] | None = None, values: Mapping[str, Any] | None = None,
          sources: Mapping[str, str] | None = None) -> Any:
    """Build the frozen dataclass ``cls`` from a TOML table, checking every key.

    ``where`` is the key prefix for messages (e.g. ``"[object]"``: ``[object].mass_kg``);
    ``rules`` the rule of each key (default: the fields' ``metadata["rule"]``); ``values`` are
    supplied by the caller rather than the file (nested sections, defaults the table overrides);
    ``sources`` names, by key, where a key was set when not in ``path`` (``--set ...``).
    """
    if not isinstance(table, Mapping):
        raise error(path, where, "a table", table)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if rules is None:
        rules = {name: f.metadata["rule"] for name, f in fields.items() if "rule" in f.metadata}
    sources = sources or {}
    unknown = sorted(set(table) - set(rules))
    if unknown:
        raise error(sources.get(unknown[0], path), f"{where}.{unknown[0]}",
                    "one of the keys " + ", ".join(sorted(rules)) + " (unknown key)")
    out: dict[str, Any] = dict(values or {})
    for name, r in rules.items():
        key = f"{where}.{name}"
        if name in table:
            out[name] = check_value(table[name], r, sources.get(name, path), key, error)
        elif name not in out and fields[name].default is dataclasses.MISSING \
                and fields[name].default_factory is dataclasses.MISSING:
            raise error(path, key, r.describe() + " (missing key)")
    return cls(**out)


def parse_list(cls: type, items: Any, path: Path | str, where: str, build: Callable[..., Any] | None = None, *,
               error: type[TableError] = TableError) -> tuple:
    """Parse an array of tables (``[[bounds]]``) into a tuple of ``cls``."""
    if items is None:
        return ()
    if not isinstance(items, list):
        raise error(path, where, "an array of tables ([[...]])", items)
    make = build or (lambda table, key: parse(cls, table, path, key, error=error))
    return tuple(make(item, f"{where}[{i}]") for i, item in enumerate(items))


__all__ = ["NONE_WORDS", "Rule", "TableError", "check_value", "parse", "parse_list", "rule", "rules_from_hints"]
