"""Sweep files (TOML): base scenarios, variations by dotted key, seeds, requirements.

``load(path)`` returns a frozen :class:`Sweep` or raises ScenarioError naming
the file, the key and what was expected (the CLI exits 2).  ``suite(paths)``
makes the plain suite of ``bench run A.toml B.toml`` (no variation).

```toml
[sweep]
name = "smoke"
scenarios = ["../scenarios/ball.toml"]   # files (relative to this one) or shipped names
seed = 7                                 # every derived seed and draw comes from it
seeds = 3                                # runs per condition, or a list of seeds; absent: the scenario's
runs = 0                                 # Monte Carlo draws of [vary] per grid point
[set]                                    # every run
"scenario.duration_s" = 20.0
[grid]                                   # every combination
"plant.tether_k" = [0.03, 0.07]
[vary]
"plant.m" = { dist = "normal", mean = 6.0, std = 0.2 }
[[require]]
bound = "depth RMS error"
pass_rate_min = 0.9
confidence = 0.95
```
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..scenario.loader import read_document
from ..scenario.schema import ScenarioError, check_value, parse, rule
from ..scenario.setfile import KEY_PATTERN
from .distributions import Draw, grid_values, parse_draw
from .stats import STATISTICS, Requirement

SECTIONS = ("sweep", "set", "grid", "vary", "require")


@dataclass(frozen=True)
class Header:
    name: str = field(metadata=rule(str))
    description: str = field(default="", metadata=rule(str))
    seed: int = field(default=0, metadata=rule(int, minimum=0))
    runs: int = field(default=0, metadata=rule(int, minimum=0, maximum=100_000))
    worst: int = field(default=8, metadata=rule(int, minimum=0, maximum=1000, doc="worst runs listed in the report"))
    reports: bool = field(default=False, metadata=rule(bool, doc="each run writes its plots and report.html too "
                                                       "(else bench report RUN_DIR makes them later); every "
                                                       "run writes summary.json and junit.xml"))
    scenarios: tuple[str, ...] = ()          # checked by _scenario_names (a string or a list of strings)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file; ``seeds`` None keeps each scenario's own seed."""

    path: Path
    header: Header
    scenarios: tuple[Path, ...]
    seeds: tuple[int, ...] | int | None
    fixed: Mapping[str, Any]
    grid: Mapping[str, tuple]
    vary: Mapping[str, Draw]
    requirements: tuple[Requirement, ...]

    @property
    def name(self) -> str:
        return self.header.name


def _flatten(table: Mapping, path: Path, section: str, is_leaf, prefix: str = "") -> dict[str, Any]:
    """``{"plant": {"m": x}}`` and ``{"plant.m": x}`` alike, as ``{"plant.m": x}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and not is_leaf(value):
            out.update(_flatten(value, path, section, is_leaf, dotted + "."))
            continue
        if not KEY_PATTERN.match(dotted):
            raise ScenarioError(path, f"[{section}].{dotted}", "a dotted scenario key such as \"plant.tether_k\" "
                                "or \"faults.0.duration_s\"")
        out[dotted] = value
    return out


def _seeds(header_table: Mapping, path: Path) -> tuple[int, ...] | int | None:
    seeds = header_table.get("seeds")
    if seeds is None:
        return None
    if isinstance(seeds, list):
        if not seeds:
            raise ScenarioError(path, "[sweep].seeds", "a number of seeds (>= 1) or a non-empty list of seeds", seeds)
        return tuple(check_value(s, rule(int, minimum=0)["rule"], path, f"[sweep].seeds[{i}]")
                     for i, s in enumerate(seeds))
    return check_value(seeds, rule(int, minimum=1, maximum=100_000)["rule"], path, "[sweep].seeds")


def _scenario_names(table: Mapping, path: Path) -> tuple[str, ...]:
    names = table.get("scenarios")
    names = [names] if isinstance(names, str) else names
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ScenarioError(path, "[sweep].scenarios", "a scenario file or name, or a non-empty list of them", names)
    return tuple(names)


def _scenario_paths(names: tuple[str, ...], path: Path) -> tuple[Path, ...]:
    from ..scenario.resolve import resolve_scenario

    out = []
    for i, name in enumerate(names):
        candidate = (path.parent / name) if not Path(name).is_absolute() else Path(name)
        resolved = candidate if candidate.exists() else resolve_scenario(name)
        if not resolved.exists():
            raise ScenarioError(path, f"[sweep].scenarios[{i}]", "an existing scenario file (relative to the sweep "
                                "file) or a shipped scenario name", name)
        out.append(resolved.resolve())
    if not out:
        raise ScenarioError(path, "[sweep].scenarios", "at least one scenario")
    return tuple(out)


REQUIRE_KEYS = {"name", "bound", "metric", "scenario", "pass_rate_min", "confidence"} | \
    {f"{s}_{side}" for s in STATISTICS for side in ("max", "min")}


def parse_requirement(table: Any, path: Path, key: str) -> Requirement:
    if not isinstance(table, Mapping):
        raise ScenarioError(path, key, "a table", table)
    for name in table:
        if name not in REQUIRE_KEYS:
            raise ScenarioError(path, f"{key}.{name}", "one of " + ", ".join(sorted(REQUIRE_KEYS)))
    text = {k: check_value(table[k], rule(str)["rule"], path, f"{key}.{k}")
            for k in ("name", "bound", "metric", "scenario") if k in table}
    limits = [k for k in table if k.endswith(("_max", "_min")) and k != "pass_rate_min"]
    if ("pass_rate_min" in table) + len(limits) != 1:
        raise ScenarioError(path, key, "exactly one of pass_rate_min or a statistic limit (p95_max, mean_max, ...)")
    if "pass_rate_min" in table:
        if "metric" in text:
            raise ScenarioError(path, f"{key}.metric",
                                "no metric with pass_rate_min (name a bound, or none: the verdict)")
        rate = check_value(table["pass_rate_min"], rule(float, minimum=0.0, maximum=1.0)["rule"], path,
                           f"{key}.pass_rate_min")
        confidence = check_value(table.get("confidence", 0.95), rule(float, minimum=0.5, maximum=0.9999)["rule"],
                                 path, f"{key}.confidence")
        name = text.get("name") or f"pass rate of {text.get('bound', 'the verdict')} >= {rate:g} at {confidence:g}"
        return Requirement(name, bound=text.get("bound"), scenario=text.get("scenario"), pass_rate_min=rate,
                           confidence=confidence)
    if "metric" not in text:
        raise ScenarioError(path, f"{key}.metric", f"the metric that {limits[0]} limits (e.g. \"rmse_depth_m\")")
    if "confidence" in table or "bound" in text:
        raise ScenarioError(path, key, "no confidence or bound with a statistic limit (they go with pass_rate_min)")
    statistic, side = limits[0].rsplit("_", 1)
    limit = check_value(table[limits[0]], rule(float)["rule"], path, f"{key}.{limits[0]}")
    name = text.get("name") or f"{statistic} of {text['metric']} {'<=' if side == 'max' else '>='} {limit:g}"
    return Requirement(name, metric=text["metric"], scenario=text.get("scenario"), statistic=statistic, side=side,
                       limit=limit)


def load(path: str | Path) -> Sweep:
    """Read and validate the sweep file at ``path`` (the scenarios it names are checked by expand)."""
    path = Path(path)
    doc = read_document(path)
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise ScenarioError(path, f"[{unknown[0]}]",
                            "one of the sections " + ", ".join(SECTIONS) + " (unknown section)")
    table = doc.get("sweep")
    if not isinstance(table, Mapping):
        raise ScenarioError(path, "[sweep]", "a table with name and scenarios")
    header = parse(Header, {k: v for k, v in table.items() if k not in ("seeds", "scenarios")}, path, "[sweep]",
                   scenarios=_scenario_names(table, path))
    for section in ("set", "grid", "vary"):
        if not isinstance(doc.get(section, {}), Mapping):
            raise ScenarioError(path, f"[{section}]", "a table of dotted scenario keys")
    fixed = _flatten(doc.get("set", {}), path, "set", lambda v: False)
    grid_raw = _flatten(doc.get("grid", {}), path, "grid", lambda v: "start" in v or "stop" in v)
    vary_raw = _flatten(doc.get("vary", {}), path, "vary", lambda v: "dist" in v)
    grid = {k: grid_values(v, path, f"[grid].{k}") for k, v in grid_raw.items()}
    vary = {k: parse_draw(v, path, f"[vary].{k}") for k, v in vary_raw.items()}
    for key in vary:
        if key in grid or key in fixed:
            raise ScenarioError(path, f"[vary].{key}", "a key not also in [grid] or [set]")
    for key in grid:
        if key in fixed:
            raise ScenarioError(path, f"[grid].{key}", "a key not also in [set]")
    if vary and header.runs == 0:
        raise ScenarioError(path, "[sweep].runs", "a number of Monte Carlo draws >= 1 when [vary] is given", 0)
    if header.runs and not vary:
        raise ScenarioError(path, "[vary]", f"distributions to draw from ([sweep].runs = {header.runs})")
    requires = doc.get("require", [])
    if not isinstance(requires, list):
        raise ScenarioError(path, "[[require]]", "an array of tables ([[require]])")
    requirements = tuple(parse_requirement(t, path, f"[[require]][{i}]") for i, t in enumerate(requires))
    return Sweep(path, header, _scenario_paths(header.scenarios, path), _seeds(table, path), fixed, grid, vary,
                 requirements)


def suite(paths: list[Path], name: str = "suite", fixed: Mapping[str, Any] | None = None) -> Sweep:
    """The plain suite of several scenario files: one run each, with its own seed (``fixed``: [set] keys)."""
    header = Header(name=name, scenarios=tuple(str(p) for p in paths))
    return Sweep(Path("(command line)"), header, tuple(Path(p).resolve() for p in paths), None, dict(fixed or {}),
                 {}, {}, ())


def runs_per_scenario(sweep: Sweep) -> int:
    points = math.prod(len(v) for v in sweep.grid.values()) if sweep.grid else 1
    seeds = 1 if sweep.seeds is None else (sweep.seeds if isinstance(sweep.seeds, int) else len(sweep.seeds))
    return points * max(sweep.header.runs, 1) * seeds
