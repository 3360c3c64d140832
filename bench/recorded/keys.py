"""The scenario keys ``bench identify --fit`` may fit: numeric keys of ``[plant]`` and ``[pool.*]``.

A key is named as ``--set`` names it (``plant.K_qw``, ``pool.mass.buoyancy_N``).  Only a key that
exists and holds one number is a lever the fit may move: ``[plant]``'s keys are bench/udrobot.toml's
(each an FMU parameter), ``[pool.<model>]``'s the number fields of a model the scenario has on.
Anything else is bad input (exit status 2) naming the key.  Each key carries its value in the
scenario (the fit's start), the range its rule allows and a scale (the size of a change that
matters: the value, or a typical size of its unit where the value is zero).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

from .. import params as robot_params
from ..errors import BadInput
from ..scenario.loader import POSITIVE_PLANT, Scenario
from ..scenario.pool import MODELS

#: FMU parameters that must not be negative (fmus/UDrobot/model.c's value checks), besides POSITIVE_PLANT.
NONNEGATIVE_PLANT = frozenset({"X_udot", "Y_vdot", "Z_wdot", "K_qu", "K_qv", "K_qw", "K_qp", "K_qq", "K_qr", "K_lu",
                               "K_lv", "K_lw", "K_lp", "K_lq", "K_lr", "x_bar", "y_bar", "p_atm", "floor_c",
                               "tether_k"})
#: The size of a change that matters, by unit, for a key whose value is zero.
TYPICAL = {"m": 0.01, "N": 0.5, "N.m": 0.05, "rad": 0.05, "kg": 0.1, "N/m": 0.01, "m/s": 0.01}


class FitKeyError(BadInput, ValueError):
    """A ``--fit`` key that is not a numeric scenario key of [plant] or [pool.*]."""


@dataclass(frozen=True)
class FitKey:
    """One key to fit: its dotted name, unit, value in the scenario, allowed range and scale."""

    key: str
    unit: str
    initial: float
    lower: float = -math.inf
    upper: float = math.inf
    scale: float = 1.0

    @property
    def table(self) -> tuple[str, str]:
        """(the scenario table, the key in it): ``("pool.mass", "buoyancy_N")``."""
        table, _, name = self.key.rpartition(".")
        return table, name


def _scale(value: float, unit: str) -> float:
    return abs(value) if value != 0.0 else TYPICAL.get(unit, 1.0)


def _plant_key(name: str, scenario: Scenario, key: str) -> FitKey:
    known = robot_params.load().plant
    if name not in known:
        raise FitKeyError(f"--fit {key}: [plant] has no key {name!r} (expected a parameter of bench/udrobot.toml "
                          "[plant], e.g. plant.K_qw)")
    value = float(scenario.plant.get(name, known[name].value))
    lower = 0.0 if name in POSITIVE_PLANT | NONNEGATIVE_PLANT else -math.inf
    return FitKey(key, known[name].unit, value, lower, math.inf, _scale(value, known[name].unit))


def _pool_key(model: str, name: str, scenario: Scenario, key: str) -> FitKey:
    cls = MODELS.get(model)
    if cls is None:
        raise FitKeyError(f"--fit {key}: no pool model [pool.{model}] (expected one of "
                          + ", ".join(f"[pool.{m}]" for m in sorted(MODELS)) + ")")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    rule = fields[name].metadata.get("rule") if name in fields else None
    if rule is None or rule.kind is not float:
        numeric = sorted(n for n, f in fields.items() if (r := f.metadata.get("rule")) is not None and r.kind is float)
        raise FitKeyError(f"--fit {key}: [pool.{model}] has no numeric key {name!r} (expected one of "
                          f"{', '.join(numeric)})")
    spec = scenario.pool.get(model)
    if spec is None:
        raise FitKeyError(f"--fit {key}: the scenario {scenario.path} has no [pool.{model}] on (declare it, with "
                          "its source, to fit its keys)")
    value = float(getattr(spec, name))
    lower = rule.minimum if rule.minimum is not None else -math.inf
    upper = rule.maximum if rule.maximum is not None else math.inf
    return FitKey(key, rule.unit, value, lower, upper, _scale(value, rule.unit))


def fit_keys(scenario: Scenario, keys: Sequence[str]) -> list[FitKey]:
    """The :class:`FitKey` of each ``--fit`` key (FitKeyError naming the first bad one)."""
    if not keys:
        raise FitKeyError("--fit: expected at least one key, e.g. --fit pool.mass.buoyancy_N")
    out = []
    for key in keys:
        parts = key.split(".")
        if len(parts) == 2 and parts[0] == "plant":
            out.append(_plant_key(parts[1], scenario, key))
        elif len(parts) == 3 and parts[0] == "pool":
            out.append(_pool_key(parts[1], parts[2], scenario, key))
        else:
            raise FitKeyError(f"--fit {key}: expected a numeric key of [plant] or [pool.<model>], as plant.K_qw or "
                              "pool.mass.buoyancy_N")
        if sum(k == key for k in keys) > 1:
            raise FitKeyError(f"--fit {key}: given twice")
    return out
