"""``bench run``: one scenario, start to verdict, with every file on disk whatever happens."""
from __future__ import annotations

import datetime
import shlex
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can

from ..calibration import trust
from ..canbus.bus import SERIAL_INTERFACES, BusSpec, open_bus
from ..errors import BadInput, RunAborted
from ..scenario.loader import Scenario
from ..telemetry.table import Telemetry, TelemetryError
from .master import CoSimulation
from .process import parse_command
from .traffic import run_load
from .verdict import RunRecord, expected_status, reserve_summary, run_files, save_summary, write_summary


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
    report: bool = True                 # the plots and report.html (junit.xml is always written)
    table: bool = True                  # print the bounds table and the verdict at the end
    fmu: Path | None = None             # the plant FMU to use instead of building fmus/UDrobot


@dataclass(frozen=True)
class RunOutcome:
    """A finished run, the one result type of ``bench run`` and of :func:`bench.api.run` (``api.Result``):
    its summary.json as a dict, the verdict's exit status, the run folder, and the master's
    :class:`~bench.cosim.verdict.RunRecord` the summary was made from (None when the run never started)."""

    summary: dict[str, Any]
    exit_status: int                    # of the verdict: 0 pass, 1 fail, 3 error
    out_dir: Path
    record: RunRecord | None = None

    @property
    def verdict(self) -> str:
        return self.summary["verdict"]

    @property
    def expect(self) -> str:
        return self.summary.get("expect", "pass")

    @property
    def as_expected(self) -> bool:
        """The verdict is the scenario's ``expect`` (a fault scenario that fails as it should)."""
        return self.verdict == self.expect

    @property
    def expected_status(self) -> int:
        """The exit status of ``bench run``: 0 when the verdict is the expected one."""
        return expected_status(self.verdict, self.expect)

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


def default_out_dir(scenario: Scenario) -> Path:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{scenario.name}-{stamp}"


def run_scenario(scenario: Scenario, options: RunOptions = RunOptions()) -> RunOutcome:
    """Run, evaluate, write summary.json, plots, report.html and junit.xml; print the bounds table."""
    if options.seed is not None:
        if options.seed < 0:
            raise BadInput(f"--seed: expected an integer >= 0, got {options.seed}")
        scenario = scenario.with_seed(options.seed)
    bus = _bus_spec(options.bus, scenario.run.bus)
    argv = _controller_argv(options.controller, scenario.run.controller)
    if argv is not None and bus.interface in SERIAL_INTERFACES:
        raise BadInput(f"--bus {bus}: a serial port has one owner, the bench: the controller it would start "
                       "cannot open it too; run the controller on the robot (or behind another adapter) and give "
                       "--controller none")
    real_esc = options.real_esc or scenario.run.real_esc
    load = run_load(scenario, bus, real_esc)
    if load.problem():                  # a real bus too slow for the run: refused before anything is written
        raise BadInput(f"{'--bus' if options.bus is not None else '[run].bus'} {load.problem()}")
    out = open_out_dir(Path(options.out_dir) if options.out_dir else default_out_dir(scenario),
                       explicit=options.out_dir is not None)
    print(f"controller: {'none (an external controller on the bus)' if argv is None else shlex.join(argv)}"
          f" --bus {bus}", flush=True)
    print("\n".join(load.lines()), flush=True)
    _on_disk(out / "summary.json", reserve_summary, scenario, out, str(bus))
    sim = CoSimulation(scenario, out, bus=bus, controller_argv=argv, realtime=options.realtime,
                       real_esc=real_esc, progress=options.progress, fmu=options.fmu)
    try:
        record: RunRecord = sim.run()
    except BadInput as exc:             # found at the start (the FMU, the controller's command): exit 2,
        sim.record.error = f"bad input: {exc}"          # and summary.json says why, not "did not finish"
        _on_disk(out / "summary.json", write_summary, sim.record)
        raise
    except OSError as exc:              # the files of the run could not be closed (a full disk)
        record = sim.record
        record.error = record.error or f"cannot write {exc.filename or out}: {exc.strerror}"
    record.counters["bus_load"] = load.summary()
    if record.error and record.error.startswith("cannot write"):
        whole_rows(out / "telemetry.csv")
    telemetry = _telemetry(out)         # read once, for the summary and the report
    try:
        summary, status = _on_disk(out / "summary.json", write_summary, record, telemetry)
    except KeyboardInterrupt as exc:    # the first signal, after the run: once more (later ones do not raise)
        record.error = record.error or f"interrupted ({exc})"
        summary, status = _on_disk(out / "summary.json", write_summary, record, telemetry)
    from ..report import NO_REPORT, RUN_OUTPUTS, ReportError, write_report    # imported when the run has ended

    try:                                # the paper's plots, junit.xml, report.html (--no-report: junit.xml)
        report0 = time.perf_counter()
        _on_disk(out, write_report, out, RUN_OUTPUTS if options.report else NO_REPORT, telemetry)
        summary["counters"]["report_wall_s"] = round(time.perf_counter() - report0, 3)
        summary["files"] = run_files(out)
        _on_disk(out / "summary.json", save_summary, out, summary)
    except (ReportError, RunAborted):
        if not record.error:            # an aborted run may have no telemetry to draw, or no disk left
            raise
    if options.table:
        print_table(summary, out if options.report else None)
    return RunOutcome(summary, status, out, record)


def _telemetry(out: Path) -> Telemetry | None:
    """The run's telemetry.csv, or None when it cannot be read (write_summary then says why)."""
    try:
        return Telemetry.load(out / "telemetry.csv")
    except TelemetryError:
        return None


def _bus_spec(option: str | None, scenario_value: str) -> BusSpec:
    """``--bus`` (None: the scenario's ``[run].bus``); an empty option is not the default."""
    where = "--bus" if option is not None else "[run].bus"
    try:
        spec = BusSpec.parse(scenario_value if option is None else option)
    except ValueError as exc:
        raise BadInput(f"{where}: {exc}") from None
    try:                                # a bus that does not exist is bad input, not a run that went wrong
        open_bus(spec).shutdown()
    except (OSError, ValueError, TypeError, ImportError, can.CanError) as exc:
        raise BadInput(f"{where} {spec}: cannot open the bus ({type(exc).__name__}: {exc})") from None
    return spec


def _controller_argv(option: str | None, scenario_value: str) -> list[str] | None:
    """``--controller`` (None: the scenario's ``[run].controller``), split like a shell would."""
    where = "--controller" if option is not None else "[run].controller"
    try:
        return parse_command(scenario_value if option is None else option)
    except (ValueError, BadInput) as exc:     # shlex: no closing quotation; an empty command line
        raise BadInput(f"{where}: expected a command line, 'default' or 'none' ({exc})") from None


def prepare_out_dir(out: Path, *, overwrite: bool = False) -> Path:
    """``bench run --out``: a non-empty folder is refused unless ``overwrite``, which clears it
    first, so that every file of a run directory belongs to that run."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out}: expected a folder, it is a file")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise BadInput(f"--out {out}: the folder is not empty (a run directory holds one run; "
                           "add --overwrite to clear it first)")
        try:
            for entry in out.iterdir():
                shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
        except OSError as exc:
            raise BadInput(f"--out {out}: cannot clear it ({exc.strerror}: {exc.filename})") from None
    return out


def open_out_dir(out: Path, *, explicit: bool = True) -> Path:
    """The run directory, created and writable.  An explicit one needs its parent folder; the
    default ``runs/...`` is created with its parents."""
    if out.exists() and not out.is_dir():
        raise BadInput(f"--out {out}: expected a folder, it is a file")
    if explicit and not out.parent.is_dir():
        raise BadInput(f"--out {out}: its parent folder {out.parent} does not exist")
    try:
        out.mkdir(parents=not explicit, exist_ok=True)
        probe = out / ".bench-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise BadInput(f"--out {out}: cannot write there ({exc.strerror})") from None
    return out


def whole_rows(path: Path) -> None:
    """Cut a telemetry file a full disk left mid-row back to its last complete row."""
    try:
        with open(path, "r+b") as f:
            size = f.seek(0, 2)
            tail = 0
            while tail < size:
                step = min(65536, size - tail)
                f.seek(size - tail - step)
                chunk = f.read(step)
                if b"\n" in chunk:
                    f.truncate(size - tail - step + chunk.rindex(b"\n") + 1)
                    return
                tail += step
            f.truncate(0)
    except FileNotFoundError:
        pass


def _on_disk(path: Path, write, *args):
    """``write(*args)``; a full disk or an unwritable file ends the run (exit 3) naming ``path``."""
    try:
        return write(*args)
    except OSError as exc:
        raise RunAborted(f"cannot write {exc.filename or path}: {exc.strerror or exc}") from None


def print_table(summary: dict, out: Path | None, stream=None) -> None:
    """The bounds table and the verdict, as a user reads them at the end of a run (on ``stream``, default stdout)."""
    stream = sys.stdout if stream is None else stream
    rows = [("bound", "value", "limit", "verdict")]
    for b in summary["bounds"]:
        unit = "" if b["unit"] == "1" else f" {b['unit']}"
        value = ("not judged" if b.get("note") else "n/a") if b["value"] is None else f"{b['value']:.4g}{unit}"
        limit = b["limit"]
        limit = (f"[{limit[0]:g}, {limit[1]:g}]" if isinstance(limit, list)
                 else f"{'<=' if b['comparator'] == 'le' else '>='} {limit:g}")
        rows.append((b["name"], value, limit, "PASS" if b["passed"] else "FAIL"))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    for i, r in enumerate(rows):
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)), file=stream)
        if i == 0:
            print("  ".join("-" * w for w in widths), file=stream)
    for b in summary["bounds"]:             # the bounds the pool does not give teeth
        if (caveat := trust.caveat(b)) is not None:
            print(f"note: {b['name']}: {caveat}", file=stream)
    rtf = summary.get("real_time_factor")
    print(f"\nscenario {summary['scenario']}  seed {summary['seed']}  sim {summary['sim_time_s']:.1f} s  "
          f"wall {summary['wall_time_s']:.1f} s  ({rtf if rtf is not None else 'n/a'}x real time)", file=stream)
    if summary.get("error"):
        print(f"error: {summary['error']}", file=stream)
    if summary.get("cut_short"):
        print(f"cut short: {summary['cut_short']}", file=stream)
    expect = summary.get("expect", "pass")
    verdict = summary["verdict"].upper() + (f" (expected {expect})" if expect != "pass" else "")
    print(f"verdict: {verdict}" + (f"   report: {out / 'report.html'}" if out is not None else ""), file=stream)
