"""``--set KEY=VALUE``: change one key of a scenario document by its dotted path.

``pilot.carry_depths_m=[1.0, 1.2]``, ``scenario.duration_s=30``, ``faults.0.start_s=5``:
the value is TOML (a bare word that is not TOML is taken as a string, so
``run.controller=none`` works); a whole section can be replaced (``bounds=[]``).  The
document is then validated like the file.
"""
from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping

from .schema import ScenarioError


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"a.b=1.5"`` -> ``("a.b", 1.5)``; ValueError naming what was expected."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ValueError(f"--set {text!r}: expected KEY=VALUE, e.g. scenario.duration_s=30")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def blame_override(error: ScenarioError, overrides: Iterable[tuple[str, Any]], source: str | Path) -> ScenarioError:
    """``error`` of a scenario changed by ``overrides``, blamed on the ``--set`` whose key it is about
    (that key, a section or item holding it, or a key inside it); unchanged when none is."""
    where = re.findall(r"[^\[\].]+", error.key.removeprefix("--set "))
    for key, value in overrides:
        parts = key.split(".")
        if where and (where[: len(parts)] == parts or parts[: len(where)] == where):
            detail = str(error).removeprefix(f"{error.path}: ").removeprefix("--set ")
            return ScenarioError(f"--set {key}={_typed(value)} (on {source}): {detail}", "", "")
    return error


def _typed(value: Any) -> str:
    """A --set value as it was typed: strings bare, other values as TOML writes them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if isinstance(value, str) else repr(value)


def apply(doc: Mapping[str, Any], overrides: Mapping[str, Any] | Iterable[tuple[str, Any]],
          source: str) -> dict[str, Any]:
    """A copy of ``doc`` with each dotted key set; ``source`` names the file in errors."""
    out = copy.deepcopy(dict(doc))
    items = overrides.items() if isinstance(overrides, Mapping) else overrides
    for key, value in items:
        parts = key.split(".")
        if not all(parts):
            raise ScenarioError(source, f"--set {key}",
                                "a dotted key SECTION.KEY (or a whole SECTION), e.g. scenario.duration_s")
        node: Any = out
        for i, part in enumerate(parts[:-1]):
            node = _child(node, part, parts[i + 1], source, ".".join(parts[: i + 1]))
        last = parts[-1]
        if isinstance(node, list):
            node[_index(node, last, source, key, append=True)] = value
        else:
            node[last] = value
    return out


def _child(node: Any, part: str, following: str, source: str, where: str) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, source, where)]
    if not isinstance(node, dict):
        raise ScenarioError(source, f"--set {where}", "a table or an array of tables to set a key in", node)
    if part not in node:
        node[part] = [] if following.isdigit() else {}
    return node[part]


def _index(items: list, part: str, source: str, where: str, append: bool = False) -> int:
    if not part.isdigit() or int(part) > len(items) or (int(part) == len(items) and not append):
        raise ScenarioError(source, f"--set {where}", f"an index 0..{len(items) - 1} of the array", part)
    if int(part) == len(items):
        items.append(None)
    return int(part)
