"""``bench run``: one scenario, start to verdict, with every file on disk whatever happens."""
from __future__ import annotations

import datetime
import sys
from dataclasses import dataclass
from pathlib import Path

from ..canbus.bus import BusSpec
from ..errors import BadInput
from ..report import write_report
from ..scenario.loader import Scenario
from .master import CoSimulation
from .process import parse_command
from .verdict import RunRecord, write_summary


@dataclass(frozen=True)
class RunOptions:
    """Command-line choices that override the scenario (None: keep the scenario's)."""

    out_dir: Path | None = None
    controller: str | None = None
    bus: str | None = None
    seed: int | None = None
    realtime: bool = False
    real_esc: bool | tuple[int, ...] = False     # True: all four ESCs are real; or thruster numbers (1-4)
    progress: bool = True
    report: bool = True
    fmu: Path | None = None             # the plant FMU to use instead of building fmus/UDrobot


@dataclass(frozen=True)
class RunOutcome:
    summary: dict
    exit_status: int
    out_dir: Path


def default_out_dir(scenario: Scenario) -> Path:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{scenario.name}-{stamp}"


def run_scenario(scenario: Scenario, options: RunOptions = RunOptions()) -> RunOutcome:
    """Run, evaluate, write summary.json, plots, report.html and junit.xml; print the bounds table."""
    if options.seed is not None:
        scenario = scenario.with_seed(options.seed)
    try:
        bus = BusSpec.parse(options.bus or scenario.run.bus)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    argv = parse_command(options.controller or scenario.run.controller)
    out = Path(options.out_dir) if options.out_dir else default_out_dir(scenario)
    out.mkdir(parents=True, exist_ok=True)
    sim = CoSimulation(scenario, out, bus=bus, controller_argv=argv, realtime=options.realtime,
                       real_esc=options.real_esc or scenario.run.real_esc, progress=options.progress,
                       fmu=options.fmu)
    record: RunRecord = sim.run()
    summary, status = write_summary(record)
    if options.report:
        write_report(out)
    print_table(summary, out)
    return RunOutcome(summary, status, out)


def print_table(summary: dict, out: Path, stream=None) -> None:
    """The bounds table and the verdict, as a user reads them at the end of a run (on ``stream``, default stdout)."""
    stream = sys.stdout if stream is None else stream
    rows = [("bound", "value", "limit", "verdict")]
    for b in summary["bounds"]:
        unit = "" if b["unit"] == "1" else f" {b['unit']}"
        value = "n/a" if b["value"] is None else f"{b['value']:.4g}{unit}"
        limit = b["limit"]
        limit = f"[{limit[0]:g}, {limit[1]:g}]" if isinstance(limit, list) else f"{'<=' if b['comparator'] == 'le' else '>='} {limit:g}"
        rows.append((b["name"], value, limit, "PASS" if b["passed"] else "FAIL"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for i, r in enumerate(rows):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)), file=stream)
        if i == 0:
            print("  ".join("-" * w for w in widths), file=stream)
    rtf = summary.get("real_time_factor")
    print(f"\nscenario {summary['scenario']}  seed {summary['seed']}  sim {summary['sim_time_s']:.1f} s  "
          f"wall {summary['wall_time_s']:.1f} s  ({rtf if rtf is not None else 'n/a'}x real time)", file=stream)
    if summary.get("error"):
        print(f"error: {summary['error']}", file=stream)
    print(f"verdict: {summary['verdict'].upper()}   report: {out / 'report.html'}", file=stream)
