"""Scenario names: ``ball`` is the shipped scenarios/ball.toml, anything else a path."""
from __future__ import annotations

from pathlib import Path

from .. import shipped


def scenarios_dir() -> Path:
    """The shipped scenarios (scenarios/ of the checkout, or of the installed package)."""
    return shipped.folder(shipped.SCENARIOS)


def shipped_scenarios() -> list[Path]:
    """The procedures shipped with the bench (``bench list``), sorted by name; not the fault scenarios."""
    return sorted(scenarios_dir().glob("*.toml"))


def resolve_scenario(name: str | Path) -> Path:
    """A path, or the name of a shipped scenario (``ball`` -> scenarios/ball.toml)."""
    path = Path(name)
    if path.exists() or path.suffix == ".toml":
        return path
    candidate = scenarios_dir() / f"{path}.toml"
    return candidate if candidate.is_file() else path
