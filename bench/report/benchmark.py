"""Benchmark of the report: ``bench benchmark report`` (or ``python -m bench.report.benchmark [rows]``).

On a synthetic run of ``rows`` 10 ms steps (49,300 rows: as long as the ball's procedure; 72,000:
the paper's 12 min plant test), prints the CPU and wall time of loading telemetry.csv, of what
``bench run`` writes after summary.json (:data:`~bench.report.RUN_OUTPUTS`: the paper's figures,
junit.xml, report.html) and of ``bench report DIR`` (:data:`~bench.report.OUTPUTS`: every plot): the
CPU time of the first pass (what a fresh ``bench run`` process pays, matplotlib's first figure
included), the least CPU and wall time of ``passes`` passes, and the size of the report.html each writes.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

from bench.report import NO_REPORT, OUTPUTS, RUN_OUTPUTS, load_summary
from bench.report.synthetic import synthetic_telemetry, write_synthetic_run
from bench.telemetry.table import Telemetry

#: Rows of the ball's procedure at its default seed (about 493 s of 10 ms steps).
BALL_ROWS = 49_300


def _least(step: Callable[[], object], passes: int) -> tuple[float, float, float]:
    """The CPU time (s) of the first of ``passes`` calls of ``step`` (in a fresh process, as in ``bench
    run``: matplotlib's fonts and caches loaded), the least CPU time and the least wall time (s)."""
    cpu, wall = [], []
    for _ in range(passes):
        c0, w0 = time.process_time(), time.perf_counter()
        step()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return cpu[0], min(cpu), min(wall)


def benchmark(rows: int = BALL_ROWS, seed: int = 0, passes: int = 3) -> dict[str, tuple[float, float, float]]:
    """(first CPU s, least CPU s, least wall s) per report step for a synthetic run of ``rows`` rows;
    prints them."""
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = write_synthetic_run(Path(tmp), synthetic_telemetry(np.random.default_rng(seed),
                                                                    duration_s=rows * 0.01))
        telemetry = Telemetry.load(run_dir / "telemetry.csv")
        summary = load_summary(run_dir / "summary.json")

        def outputs(chosen) -> Callable[[], object]:
            return lambda: [output(run_dir, summary, telemetry) for output in chosen]

        timings, pages = {}, {}
        for name, step, page in (
                ("load telemetry.csv", lambda: Telemetry.load(run_dir / "telemetry.csv"), False),
                ("bench run --no-report (junit.xml)", outputs(NO_REPORT), False),
                ("bench run (3 PNG, report.html, junit.xml)", outputs(RUN_OUTPUTS), True),
                ("bench report DIR (every PNG, without load)", outputs(OUTPUTS), True)):
            timings[name] = _least(step, passes)
            if page:
                pages[name] = (run_dir / "report.html").stat().st_size
        size = (run_dir / "telemetry.csv").stat().st_size
    print(f"report: a synthetic run of {rows:,} rows x {len(telemetry.names)} columns ({size / 1e6:.1f} MB of "
          f"telemetry.csv); least of {passes} passes")
    print(f"  {'step':<44} {'CPU first (s)':>13} {'CPU least (s)':>13} {'wall least (s)':>14} {'report.html':>12}")
    for name, (first, cpu, wall) in timings.items():
        page = f"{pages[name] / 1e6:.2f} MB" if name in pages else ""
        print(f"  {name:<44} {first:13.3f} {cpu:13.3f} {wall:14.3f} {page:>12}")
    return timings


def run() -> None:
    """``bench benchmark report``."""
    benchmark()


if __name__ == "__main__":
    benchmark(int(sys.argv[1]) if len(sys.argv) > 1 else BALL_ROWS)
