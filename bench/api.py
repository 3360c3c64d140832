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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from .cosim.runner import RunOptions, RunOutcome, run_scenario
from .cosim.verdict import RunRecord
from .scenario.loader import Scenario, load as _load
from .scenario.resolve import resolve_scenario

__all__ = ["Result", "Scenario", "load", "run"]


def load(path: str | Path, overrides: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> Scenario:
    """The validated scenario at ``path`` (or a shipped name: ``"ball"``, ``"faults/esc_dead"``),
    with ``overrides`` set by dotted key (``{"pilot.carry_depths_m": [1.0]}``) before validation."""
    return _load(resolve_scenario(path), overrides=overrides)


@dataclass(frozen=True)
class Result:
    """A finished run: its summary.json as a dict, the verdict, the run folder."""

    summary: dict[str, Any]
    out_dir: Path
    exit_status: int                  # of the verdict: 0 pass, 1 fail, 3 error
    expected_status: int              # ``bench run``'s: 0 when the verdict is the scenario's ``expect``
    record: RunRecord | None

    @property
    def verdict(self) -> str:
        return self.summary["verdict"]

    @property
    def expect(self) -> str:
        return self.summary.get("expect", "pass")

    @property
    def as_expected(self) -> bool:
        return self.verdict == self.expect

    @property
    def bounds(self) -> list[dict[str, Any]]:
        return self.summary["bounds"]

    def bound(self, name: str) -> dict[str, Any]:
        """The bound called ``name`` (KeyError naming the bounds there are)."""
        for b in self.bounds:
            if b["name"] == name:
                return b
        raise KeyError(f"{name!r}: no such bound; the run has {[b['name'] for b in self.bounds]}")

    @property
    def files(self) -> dict[str, Path]:
        return {name: self.out_dir / rel for name, rel in self.summary.get("files", {}).items()}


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
    outcome: RunOutcome = run_scenario(scenario, options)
    return Result(outcome.summary, outcome.out_dir, outcome.exit_status, outcome.expected_status, outcome.record)
