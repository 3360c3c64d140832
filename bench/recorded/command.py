"""``bench judge LOG --scenario S``: read the log, check it is a run of S, judge it, write the folder.

Everything is checked before anything is written; the folder is written whole into a temporary folder
beside ``--out`` and moved into place, so a failure leaves no half-written folder.
"""
from __future__ import annotations

import datetime
import json
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from ..errors import BadInput
from ..report import plot_options
from ..report.html import write_html
from ..report.junit import write_junit
from ..scenario.loader import Scenario
from .judge import exit_status, summary_of, table
from .log import read_log
from .match import check_scenario, require
from .nodes import NodeMap
from .plots import write_plots


@dataclass(frozen=True)
class Judged:
    """What ``bench judge`` did: the summary, the folder it wrote, its exit status (0 the verdict the scenario
    expects, a pass but for a fault scenario; 1 another)."""

    summary: dict[str, Any]
    out_dir: Path
    status: int


def judge_log(log: str | Path, scenario: Scenario, *, nodes: NodeMap | None = None, out: str | Path | None = None,
              overwrite: bool = False, stream: TextIO | None = None) -> Judged:
    """Judge the CAN log ``log`` as a run of ``scenario`` (see :mod:`bench.recorded.judge`); print the table on
    ``stream`` (default stdout), write ``out`` (default ``runs/judge-<scenario>-<time>``).  Raises
    :class:`~bench.recorded.log.LogError` (exit status 2) for a log that cannot be judged, before writing."""
    out_dir = Path(out) if out is not None else _default_out(scenario)
    _check_out(out_dir, overwrite, explicit=out is not None)
    run = read_log(log, nodes=nodes, plant=scenario.plant, carry_depths=len(scenario.pilot.carry_depths_m))
    require(run, "depth", "setpoint", why="judging needs the depth sensor and the pilot's references")
    check_scenario(run, scenario)
    summary = summary_of(run, scenario)
    _write(out_dir, summary, run)
    print(table(summary), file=stream or sys.stdout)
    print(f"report: {out_dir / 'report.html'}", file=stream or sys.stdout)
    return Judged(summary, out_dir, exit_status(summary))


def _default_out(scenario: Scenario) -> Path:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"judge-{scenario.name}-{stamp}"


def _check_out(out: Path, overwrite: bool, explicit: bool) -> None:
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out}: expected a folder, it is a file")
    if explicit and not out.parent.is_dir():
        raise BadInput(f"--out {out}: its parent folder {out.parent} does not exist")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise BadInput(f"--out {out}: not empty (every file of the folder belongs to one judgement); "
                       "give an empty or new folder, or --overwrite")


def _write(out: Path, summary: dict[str, Any], run) -> None:
    """The folder, built in a temporary folder beside ``out`` and moved into place."""
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise BadInput(f"--out {out}: cannot write beside it ({exc.strerror})") from None
    try:
        run.telemetry.save(tmp / "telemetry.csv")
        options = plot_options(summary)
        plots = write_plots(run.telemetry, tmp, options, {**run.plant, **summary["plant"]})
        summary["files"] = {}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        write_junit(tmp / "junit.xml", summary)
        write_html(tmp / "report.html", summary, run.telemetry, plots)
        summary["files"] = {p.name: p.name for p in sorted(tmp.iterdir())}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise BadInput(f"--out {out}: cannot write it ({exc.strerror or exc})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
