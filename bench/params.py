"""The robot's physical parameters, read from ``bench/udrobot.toml``.

That file is the one source of truth: the FMU build writes its values into the
FMU (parameter start values and C defaults), the NumPy twin and the controller's
default configuration read them through this module.  Values are SI.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Mapping


@dataclass(frozen=True)
class Parameter:
    """One physical constant: value (SI), unit, what it is and where it comes from."""

    name: str
    value: float
    unit: str
    doc: str
    source: str


@dataclass(frozen=True)
class RobotParameters:
    """All sections of the parameter file, each a read-only name -> Parameter map."""

    plant: Mapping[str, Parameter]
    esc: Mapping[str, Parameter]
    gripper: Mapping[str, Parameter]
    sensors: Mapping[str, Parameter]
    path: Path

    def values(self, section: str) -> dict[str, float]:
        """The values of one section as a plain ``{name: value}`` dict."""
        return {name: p.value for name, p in getattr(self, section).items()}


SECTIONS = ("plant", "esc", "gripper", "sensors")


def default_path() -> Path:
    """Where the packaged parameter file lives."""
    return Path(str(resources.files("bench") / "udrobot.toml"))


def load(path: str | Path | None = None) -> RobotParameters:
    """Read and check a parameter file (the packaged one by default)."""
    path = Path(path) if path is not None else default_path()
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    sections = {}
    for section in SECTIONS:
        entries = {}
        for name, entry in doc.get(section, {}).items():
            try:
                value = float(entry["value"])
                unit, text, source = str(entry["unit"]), str(entry["doc"]), str(entry["source"])
            except (KeyError, TypeError, ValueError) as exc:
                raise ValueError(
                    f"{path}: [{section}].{name}: expected a table with value (number), unit, doc and source"
                ) from exc
            entries[name] = Parameter(name, value, unit, text, source)
        sections[section] = MappingProxyType(entries)
    return RobotParameters(path=path, **sections)
