"""Benchmark of the report: ``bench benchmark report`` (or ``python -m bench.report.benchmark [rows]``).

On a synthetic run of ``rows`` 10 ms steps (49,300 rows: as long as the ball's procedure; 72,000:
the paper's 12 min plant test), prints the CPU and wall time of loading telemetry.csv, of what
``bench run`` writes after summary.json (:data:`~bench.report.RUN_OUTPUTS`: the paper's figures,
junit.xml, report.html) and of ``bench report DIR`` (:data:`~bench.report.OUTPUTS`: every plot),
the least of ``passes`` passes each, and the size of report.html.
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


def _least(step: Callable[[], object], passes: int) -> tuple[float, float]:
    """The least CPU time (s) and the least wall time (s) of ``passes`` calls of ``step``."""
    cpu, wall = [], []
    for _ in range(passes):
        c0, w0 = time.process_time(), time.perf_counter()
        step()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return min(cpu), min(wall)


def benchmark(rows: int = BALL_ROWS, seed: int = 0, passes: int = 3) -> dict[str, tuple[float, float]]:
    """(CPU s, wall s) per report step for a synthetic run of ``rows`` rows; prints them."""
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = write_synthetic_run(Path(tmp), synthetic_telemetry(np.random.default_rng(seed),
                                                                    duration_s=rows * 0.01))
        telemetry = Telemetry.load(run_dir / "telemetry.csv")
        summary = load_summary(run_dir / "summary.json")

        def outputs(chosen) -> Callable[[], object]:
            return lambda: [output(run_dir, summary, telemetry) for output in chosen]

        timings = {
            "load telemetry.csv": _least(lambda: Telemetry.load(run_dir / "telemetry.csv"), passes),
            "bench run --no-report (junit.xml)": _least(outputs(NO_REPORT), passes),
            "bench run (3 PNG, report.html, junit.xml)": _least(outputs(RUN_OUTPUTS), passes),
            "bench report DIR (every PNG, without load)": _least(outputs(OUTPUTS), passes),
        }
        page = (run_dir / "report.html").stat().st_size
        size = (run_dir / "telemetry.csv").stat().st_size
    print(f"report: a synthetic run of {rows:,} rows x {len(telemetry.names)} columns ({size / 1e6:.1f} MB of "
          f"telemetry.csv); least of {passes} passes; report.html {page / 1e6:.2f} MB")
    print(f"  {'step':<44} {'CPU (s)':>8} {'wall (s)':>9}")
    for name, (cpu, wall) in timings.items():
        print(f"  {name:<44} {cpu:8.3f} {wall:9.3f}")
    return timings


def run() -> None:
    """``bench benchmark report``."""
    benchmark()


if __name__ == "__main__":
    benchmark(int(sys.argv[1]) if len(sys.argv) > 1 else BALL_ROWS)
