"""Expand a sweep into its runs: each a resolved scenario document, its seed and its content hash.

Variations are applied to the parsed TOML of the base scenario before it is
validated, so the scenario loader checks every resolved run; an error names
the sweep file and the varied key.  Draws and seeds derive from the sweep seed
only (``numpy.random.SeedSequence``): the same sweep file gives the same runs.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import params as robot_params
from ..scenario.loader import from_document, read_document
from ..scenario.schema import ScenarioError
from ..scenario.setfile import dotted
from .spec import Sweep


@dataclass(frozen=True)
class RunPlan:
    """One run of a sweep."""

    id: str                       # folder name under runs/, e.g. "ball-0003"
    scenario: str                 # the base scenario's name
    base: Path                    # the base scenario file
    varied: Mapping[str, Any]     # dotted key -> value of this run (grid and draws)
    seed: int
    doc: Mapping[str, Any]        # the resolved scenario document (seed included)
    hash: str                     # sha256 of the resolved document: the resume key


def content_hash(doc: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _segments(key: str) -> list[str | int]:
    return [int(s) if s.isdigit() else s for s in key.split(".")]


def get_value(doc: Mapping, key: str) -> Any:
    node: Any = doc
    for s in _segments(key):
        try:
            node = node[s]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def set_value(doc: dict, key: str, value: Any, where: str, sweep_path: Path) -> None:
    """``doc[a][b]... = value`` for the dotted ``key`` (missing tables are created)."""
    *parents, last = _segments(key)
    node: Any = doc
    for s in parents:
        if isinstance(s, int):
            if not isinstance(node, list) or s >= len(node):
                raise ScenarioError(sweep_path, where, f"an index of an existing array of tables (no item {s})")
            node = node[s]
        else:
            if not isinstance(node, dict):
                raise ScenarioError(sweep_path, where, "a key inside a table of the scenario")
            node = node.setdefault(s, {})
    if isinstance(last, int) != isinstance(node, list) or (isinstance(last, int) and last >= len(node)):
        raise ScenarioError(sweep_path, where, "a key inside a table, or an existing index of a list")
    node[last] = value


def base_value(doc: Mapping, key: str) -> float | None:
    """The value a relative draw scales: the document's, else the robot's default for plant.*."""
    value = get_value(doc, key)
    if value is None and key.startswith("plant.") and key.count(".") == 1:
        known = robot_params.load().plant
        name = key.split(".", 1)[1]
        value = known[name].value if name in known else None
    return value


def _seed(root: int, *path: int) -> int:
    return int(np.random.SeedSequence([root, *path]).generate_state(1)[0])


def _explain(exc: ScenarioError, sweep: Sweep, plan_id: str, varied: Mapping[str, Any]) -> ScenarioError:
    key = dotted(exc.key)
    for section, table in (("set", sweep.fixed), ("grid", sweep.grid), ("vary", sweep.vary)):
        for k in table:
            if key == k or key.startswith(k + "."):
                return ScenarioError(sweep.path, f"[{section}].{k}", f"values the scenario accepts (run {plan_id}: "
                                     f"{exc.path}: {exc.key}: expected {exc.expected})",
                                     varied.get(k, sweep.fixed.get(k)))
    return ScenarioError(sweep.path, "(variations)", f"a run the scenario accepts (run {plan_id}, varied "
                         f"{dict(varied)}: {exc})")


def _conditions(sweep: Sweep) -> list[tuple[int, int, dict[str, Any]]]:
    """(grid point, draw, values of the grid keys) in the order of the file."""
    keys = list(sweep.grid)
    points = list(itertools.product(*(sweep.grid[k] for k in keys))) if keys else [()]
    draws = range(max(sweep.header.runs, 1))
    return [(p, j, dict(zip(keys, values))) for p, values in enumerate(points) for j in draws]


def _seeds(sweep: Sweep, doc: Mapping, point: int, draw: int) -> list[int]:
    if sweep.seeds is None:
        return [int(get_value(doc, "scenario.seed") or 0)]
    if isinstance(sweep.seeds, tuple):
        return list(sweep.seeds)
    return [_seed(sweep.header.seed, 1, point, draw, s) for s in range(sweep.seeds)]


def expand(sweep: Sweep) -> list[RunPlan]:
    """Every run of the sweep, validated by the scenario loader (ScenarioError otherwise)."""
    plans: list[RunPlan] = []
    bounds: dict[str, set[str]] = {}
    for base in sweep.scenarios:
        base_doc = read_document(base)
        scenario = from_document(base_doc, base)             # the base itself must be valid
        name = scenario.name
        bounds[name] = {b.name for b in scenario.bounds}
        controller_config = get_value(base_doc, "run.controller_config")
        number = 0
        for point, draw, grid_values in _conditions(sweep):
            doc = copy.deepcopy(base_doc)
            if controller_config:          # relative to the base file, wherever the resolved file goes
                doc["run"]["controller_config"] = str((base.parent / controller_config).resolve())
            for key, value in sweep.fixed.items():
                set_value(doc, key, copy.deepcopy(value), f"[set].{key}", sweep.path)
            for key, value in grid_values.items():
                set_value(doc, key, copy.deepcopy(value), f"[grid].{key}", sweep.path)
            varied = dict(grid_values)
            rng = np.random.default_rng([sweep.header.seed, 2, point, draw])
            for key, draw_spec in sweep.vary.items():
                value = draw_spec.dist.sample(rng)
                if draw_spec.relative:
                    ref = base_value(doc, key)
                    if not isinstance(ref, (int, float)) or isinstance(ref, bool):
                        raise ScenarioError(sweep.path, f"[vary].{key}.relative", "a key with a numeric value in the "
                                            f"scenario {base.name} or in bench/udrobot.toml to scale", ref)
                    value = float(ref) * value
                set_value(doc, key, value, f"[vary].{key}", sweep.path)
                varied[key] = value
            for seed in _seeds(sweep, doc, point, draw):
                run_doc = copy.deepcopy(doc)
                run_doc.setdefault("scenario", {})["seed"] = seed
                plan_id = f"{name}-{number:04d}"
                try:
                    from_document(run_doc, base)
                except ScenarioError as exc:
                    raise _explain(exc, sweep, plan_id, varied) from None
                plans.append(RunPlan(plan_id, name, base, dict(varied), seed, run_doc, content_hash(run_doc)))
                number += 1
    ids = [p.id for p in plans]
    if len(set(ids)) != len(ids):
        raise ScenarioError(sweep.path, "[sweep].scenarios", "scenarios with different [scenario].name (run folders "
                            "are named after them)")
    _check_requirements(sweep, bounds)
    return plans


def _check_requirements(sweep: Sweep, bounds: Mapping[str, set[str]]) -> None:
    """A requirement's scenario is one of the sweep's, and the bound it counts is a bound of each scenario it
    covers (a misspelt name would otherwise count no run as passing, and fail the sweep for no reason)."""
    for i, req in enumerate(sweep.requirements):
        key = f"[[require]][{i}]"
        if req.scenario is not None and req.scenario not in bounds:
            raise ScenarioError(sweep.path, f"{key}.scenario", "the name of one of the sweep's scenarios: "
                                + ", ".join(sorted(bounds)), req.scenario)
        if req.bound is None:
            continue
        for name in ([req.scenario] if req.scenario else sorted(bounds)):
            if req.bound not in bounds[name]:
                raise ScenarioError(sweep.path, f"{key}.bound", f"the name of a [[bounds]] of the scenario {name}: "
                                    + ", ".join(repr(b) for b in sorted(bounds[name])), req.bound)
