"""``--set-file FILE``: a TOML of scenario keys applied to a scenario before any ``--set``.

    # identified.toml (bench identify), or written by hand
    [pool.mass]
    buoyancy_N = 4.2
    com_y_m = -0.006
    [plant]
    K_qw = 13.1

Tables are flattened into the dotted keys of ``--set`` (``pool.mass.buoyancy_N = 4.2``); a value
that is an array or an inline table replaces the key as a whole, as ``--set`` does.  The keys
are checked when the scenario loads; an error about one of them names the set-file, the key and
what was expected, not the scenario.
"""
from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping

from .loader import SECTIONS, Scenario, load as load_scenario
from .schema import ScenarioError

KEY_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))+$")


def load_set_file(path: str | Path) -> dict[str, Any]:
    """The dotted keys of the set-file at ``path`` and their values, in the file's order
    (ScenarioError naming the file and the key)."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        raise ScenarioError(path, "(file)", "an existing set-file (a TOML of scenario keys)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(path, "(file)", f"valid TOML ({exc})") from None
    except OSError as exc:
        raise ScenarioError(path, "(file)", f"a readable file ({exc.strerror})") from None
    keys = _flatten(doc, path)
    if not keys:
        raise ScenarioError(path, "(file)", "at least one scenario key, e.g. [plant] K_qw = 13.1")
    return keys


def _flatten(table: Mapping[str, Any], path: Path, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if not prefix and key not in SECTIONS:
            raise ScenarioError(path, f"[{key}]", "a scenario section: " + ", ".join(SECTIONS) + " (unknown section)")
        if isinstance(value, dict) and not _inline(value):
            out.update(_flatten(value, path, dotted + "."))
            continue
        if not KEY_PATTERN.match(dotted):
            raise ScenarioError(path, dotted, "a key inside a section, e.g. [plant] K_qw = 13.1 or "
                                "[pool.mass] buoyancy_N = 4.2")
        out[dotted] = value
    return out


def _inline(table: dict) -> bool:
    """A table that is a value rather than a section: tomllib gives both as dicts; only the empty one counts."""
    return not table


def dotted(scenario_key: str) -> str:
    """A key as the scenario loader names it in errors, dotted: ``[pool.mass].com_y_m`` -> ``pool.mass.com_y_m``."""
    text = scenario_key.replace("[[", "").replace("]]", "").replace("[", ".").replace("]", "")
    return re.sub(r"\.+", ".", text).strip(".")


def explain(exc: ScenarioError, keys: Mapping[str, Any], set_file: str | Path,
            later: Iterable[str] = ()) -> ScenarioError:
    """``exc`` of a scenario loaded with the set-file's ``keys``, as an error of the set-file when it is
    about one of them (and no later ``--set`` changed that key); else ``exc`` itself."""
    key = dotted(exc.key)
    later = set(later)
    for k in keys:
        if (key == k or key.startswith(k + ".") or k.startswith(key + ".")) and k not in later:
            return ScenarioError(set_file, k, f"{exc.expected} (in the scenario {exc.path} as {exc.key})",
                                 keys[k])
    return exc


def load_with(scenario: str | Path, set_file: str | Path | None = None,
              overrides: Iterable[tuple[str, Any]] = (), keys: Mapping[str, Any] | None = None) -> Scenario:
    """The scenario at ``scenario`` with the set-file's keys (``keys``, when already read), then ``overrides``
    (``--set``), validated; an error about a set-file key names the set-file."""
    if set_file is None:
        return load_scenario(scenario, overrides=list(overrides))
    keys = load_set_file(set_file) if keys is None else keys
    overrides = list(overrides)
    try:
        return load_scenario(scenario, overrides=[*keys.items(), *overrides])
    except ScenarioError as exc:
        raise explain(exc, keys, set_file, [k for k, _ in overrides]) from None


def check(scenarios: Iterable[str | Path], set_file: str | Path) -> dict[str, Any]:
    """The set-file's keys, checked against each scenario (ScenarioError naming the set-file)."""
    keys = load_set_file(set_file)
    for scenario in scenarios:
        load_with(scenario, set_file, keys=keys)
    return keys
