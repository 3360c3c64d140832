"""The folders shipped with the bench: the scenarios and the FMU sources.

In the repository they stay at the top (``scenarios/``, ``fmus/``); building a wheel maps
them into the package as ``bench/_shipped/scenarios`` and ``bench/_shipped/fmus``
(pyproject.toml), so that an installed bench can run ``bench run ball`` and build its FMU.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

SCENARIOS = "scenarios"
FMU_SOURCES = "fmus"


def folder(name: str) -> Path:
    """``scenarios`` or ``fmus``: inside the installed package (read with importlib.resources),
    else at the top of the source checkout (an editable install, a plain clone)."""
    packaged = resources.files(__package__).joinpath("_shipped", name)
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parent.parent / name
