"""The bench from Python: load a scenario, run it, read the result.

    >>> from bench import api
    >>> s = api.load("ball", {"scenario.duration_s": 30})      # a shipped name or a path
    >>> result = api.run(s, out="runs/ball-short")              # quiet: prints nothing
    >>> result.verdict, result.as_expected, result.bound("depth RMS error")["value"]

``run`` raises :class:`~bench.errors.BadInput` for bad input (exit status 2 of
``bench run``); a run that aborts is not an exception: its ``verdict`` is
``"error"`` and the files recorded until then are in ``result.out_dir``.
"""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping

from .cosim.runner import RunOptions, RunOutcome, run_scenario
from .scenario.loader import Scenario
from .scenario.resolve import resolve_scenario
from .scenario.setfile import load_with

__all__ = ["Result", "Scenario", "load", "run"]


def load(path: str | Path, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = (),
         set_file: str | Path | None = None) -> Scenario:
    """The validated scenario at ``path`` (or a shipped name: ``"ball"``, ``"faults/esc_dead"``),
    with ``overrides`` set by dotted key (``{"pilot.carry_depths_m": [1.0]}``) before validation;
    ``set_file``: a TOML of scenario keys (``bench run --set-file``) applied before ``overrides``."""
    items = list(overrides.items() if isinstance(overrides, Mapping) else overrides)
    return load_with(resolve_scenario(path), set_file, items)


#: A finished run: its summary.json as a dict, ``verdict``, ``as_expected``, ``bound(name)``, ``files``,
#: the run folder (the one result type of a run, :class:`bench.cosim.runner.RunOutcome`).
Result = RunOutcome


def run(scenario: Scenario | str | Path, out: str | Path | None = None, *, quiet: bool = True,
        report: bool = True, seed: int | None = None, controller: str | None = None, bus: str | None = None,
        fmu: str | Path | None = None) -> Result:
    """Run ``scenario`` (a :class:`Scenario`, a path or a shipped name) and check its bounds.

    ``out`` is the run folder (default: a new temporary folder, kept); ``quiet`` (default) prints
    nothing, ``quiet=False`` shows the progress bar and the bounds table like ``bench run``;
    ``report=False`` skips the plots and report.html (junit.xml is written).  The other keywords are those of
    ``bench run`` (None keeps the scenario's).
    """
    if not isinstance(scenario, Scenario):
        scenario = load(scenario)
    out_dir = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix=f"bench-{scenario.name}-"))
    options = RunOptions(out_dir=out_dir, controller=controller, bus=bus, seed=seed, progress=not quiet,
                         report=report, table=not quiet, fmu=Path(fmu) if fmu is not None else None)
    return run_scenario(scenario, options)
