"""Benchmark of the report pipeline: ``python -m bench.report.benchmark [rows]``.

Prints how long loading telemetry.csv, computing the summary metrics, the
plots and the whole ``write_report`` take for a synthetic run of ``rows``
10 ms steps (72,000 rows = a 12 min test like the paper's plant test).
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.report import write_report
from bench.metrics import summary_metrics
from bench.report.plots import write_plots
from bench.report.synthetic import synthetic_telemetry, write_synthetic_run
from bench.telemetry.table import Telemetry


def benchmark(rows: int = 72_000, seed: int = 0) -> dict[str, float]:
    """Seconds (wall clock) per report step for a synthetic run of ``rows`` rows; prints them."""
    timings: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = write_synthetic_run(Path(tmp), synthetic_telemetry(np.random.default_rng(seed),
                                                                    duration_s=rows * 0.01))
        steps = (
            ("load telemetry.csv", lambda: Telemetry.load(run_dir / "telemetry.csv")),
            ("summary metrics", lambda: summary_metrics(telemetry)),
            ("plots (4 PNG)", lambda: write_plots(telemetry, run_dir)),
            ("write_report (all)", lambda: write_report(run_dir)),
        )
        telemetry = None
        for name, step in steps:
            start = time.perf_counter()
            result = step()
            timings[name] = time.perf_counter() - start
            if telemetry is None:
                telemetry = result
        size = (run_dir / "telemetry.csv").stat().st_size
    print(f"report benchmark: {rows:,} rows x {len(telemetry.names)} columns ({size / 1e6:.1f} MB)")
    for name, seconds in timings.items():
        print(f"  {name:<22} {seconds:7.3f} s")
    return timings


if __name__ == "__main__":
    benchmark(int(sys.argv[1]) if len(sys.argv) > 1 else 72_000)
