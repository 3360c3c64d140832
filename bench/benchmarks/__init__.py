"""Benchmarks: commands that print figures to compare across commits (never timed tests).

``bench benchmark [NAME ...]``; each entry runs with its defaults and prints its figures.
"""
from __future__ import annotations

from typing import Callable


def _fmu() -> None:
    from . import fmu
    fmu.run()


def _bus() -> None:
    from . import bus
    bus.run()


def _run() -> None:
    from . import run
    run.run()


def _pool() -> None:
    from . import run
    run.pool_cost()


def _reaction() -> None:
    from . import reaction
    reaction.run()


def _table() -> None:
    from . import table
    table.run()


def _startup() -> None:
    from . import startup
    startup.run()


def _step() -> None:
    from . import step
    step.run()


def _sweep() -> None:
    from . import sweep
    sweep.run()


def _realtime() -> None:
    from . import realtime
    realtime.run()


def _report() -> None:
    from ..report import benchmark
    benchmark.run()


def _identify() -> None:
    from . import identify
    identify.run()


def _soak() -> None:
    from . import soak
    soak.run()


#: name -> callable printing its figures (modules are imported only when run).
BENCHMARKS: dict[str, Callable[[], None]] = {"fmu": _fmu, "bus": _bus, "run": _run, "startup": _startup,
                                             "step": _step, "pool": _pool, "reaction": _reaction, "report": _report,
                                             "sweep": _sweep, "soak": _soak, "realtime": _realtime, "table": _table,
                                             "identify": _identify}
#: what ``bench benchmark`` runs when no name is given: the table of start-up, step against its floor, the
#: smoke sweep's loop share and parallel scaling (the others by name: ``bench benchmark fmu bus run pool ...``).
DEFAULT: tuple[str, ...] = ("table",)
