"""TOML out (tomllib reads, it does not write): one value (:func:`value`), a scenario document (:func:`dumps`).

Only what scenario files hold: tables of scalars, lists and inline tables, and
arrays of tables (``[[faults]]``, ``[[bounds]]``).  ``tomllib.loads(dumps(doc)) == doc``.
The key references (``bench list --keys``) write defaults with :func:`value` too, short.
"""
from __future__ import annotations

import json
import math
from typing import Any, Mapping


def value(v: Any, *, short: bool = False) -> str:
    """``v`` as a TOML value.  A float exactly (``repr``: read back, the same float), or ``short``
    as ``%g`` for people (the key references: ``1``, ``0.8``)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else f"{v:g}" if short else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)      # a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x, short=short) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {value(x, short=short)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)


def dumps(doc: Mapping[str, Any]) -> str:
    """The TOML text of ``doc`` (top-level scalars first, then tables, then arrays of tables)."""
    lines = [f"{_key(k)} = {value(v)}" for k, v in doc.items()
             if not isinstance(v, Mapping) and not _is_table_array(v)]
    for k, v in doc.items():
        if isinstance(v, Mapping):
            lines += ["", f"[{_key(k)}]"] + [f"{_key(a)} = {value(b)}" for a, b in v.items()]
    for k, v in doc.items():
        if _is_table_array(v):
            for item in v:
                lines += ["", f"[[{_key(k)}]]"] + [f"{_key(a)} = {value(b)}" for a, b in item.items()]
    return "\n".join(lines).lstrip("\n") + "\n"
