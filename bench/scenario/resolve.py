"""Scenario names: ``ball`` is the shipped scenarios/ball.toml, anything else a path."""
from __future__ import annotations

import difflib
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


def shipped_names() -> list[str]:
    """Every shipped scenario by the name ``bench run`` takes (``ball``, ``faults/controller_crash``)."""
    root = scenarios_dir()
    return sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob("*.toml"))


def did_you_mean(name: str | Path) -> str:
    """" (did you mean ball?)" for a name close to a shipped scenario's, else ""."""
    close = difflib.get_close_matches(Path(name).with_suffix("").as_posix(), shipped_names(), n=3)
    return f" (did you mean {' or '.join(close)}? bench list shows them)" if close else ""
