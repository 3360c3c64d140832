"""Runs sharing a machine: the same 8 short runs with 1, 2, 4 and 8 workers.

``bench benchmark sweep`` (or ``python -m bench.benchmarks.sweep [DURATION_S]``)
prints, for each worker count, the aggregate throughput (simulated seconds per
wall second, summed over the runs, start-up included) and the median per-run
real-time factor, once with the lockstep waits blocking (the default, see
:mod:`bench.canbus.wait`) and once polling for 2 ms before they block (what
``UDROBOT_BENCH_SPIN_S=0.002`` sets).  Run reports are off; the wall time ends with the
runs (the sweep's report.html is timed apart by the overhead figure).
"""
from __future__ import annotations

import contextlib
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

RUNS = 8
WORKERS = (1, 2, 4, 8)


def _sweep_file(folder: Path, duration_s: float, runs: int = RUNS) -> Path:
    descent = Path(__file__).resolve().parents[2] / "sweeps" / "descent.toml"
    path = folder / "bench-sweep.toml"
    path.write_text(f'[sweep]\nname = "benchmark"\nscenarios = ["{descent}"]\nseed = 1\nseeds = {runs}\n'
                    f'reports = false\n[set]\n"scenario.duration_s" = {duration_s}\n')
    return path


def measure(workers: int, spin_s: float | None, duration_s: float, runs: int = RUNS) -> dict:
    from ..sweep.runner import SweepOptions, run_sweep
    from ..sweep.spec import load

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        sweep = load(_sweep_file(Path(tmp), duration_s, runs))
        with contextlib.redirect_stdout(io.StringIO()):
            outcome = run_sweep(sweep, SweepOptions(out_dir=Path(tmp) / "out", workers=workers, progress=False,
                                                    spin_s=spin_s))
        wall = outcome.doc["wall_time_s"]        # until the last run is in (not the sweep's report.html)
    runs = outcome.doc["runs"]
    sim = sum(r["sim_time_s"] or 0.0 for r in runs)
    return {"workers": workers, "wall_s": wall, "aggregate": sim / wall, "errors": outcome.doc["counts"]["error"],
            "per_run_rtf": statistics.median(r["real_time_factor"] or 0.0 for r in runs),
            "run_wall_s": sum(r["wall_time_s"] for r in runs)}


def overhead(runs: int = 20, duration_s: float = 10.0) -> dict:
    """The sweep's own share of a sweep's wall time (1 worker: everything outside the runs is the sweep's)."""
    from ..sweep.runner import SweepOptions, run_sweep
    from ..sweep.spec import load

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        path = _sweep_file(Path(tmp), duration_s)
        path.write_text(path.read_text().replace(f"seeds = {RUNS}", f"seeds = {runs}"))
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            outcome = run_sweep(load(path), SweepOptions(out_dir=Path(tmp) / "out", workers=1, progress=False))
        wall = time.perf_counter() - t0
    records = outcome.doc["runs"]
    in_runs = sum(r["wall_time_s"] for r in records)
    report_s = wall - outcome.doc["wall_time_s"]
    start_up = statistics.median(r["wall_time_s"] - (r["loop_wall_s"] or 0.0) for r in records)
    print(f"sweep  overhead: {runs} runs of {duration_s:g} s, 1 worker, run reports off: {wall:.1f} s of wall time, "
          f"{in_runs:.1f} s in the runs -> {100 * (1 - in_runs / wall):.1f} % outside them, of which the sweep's "
          f"report.html {report_s:.1f} s; a run's start-up and wrap-up (FMU, controller process, bus, summary) "
          f"{start_up:.2f} s (median)", flush=True)
    return {"wall_s": wall, "in_runs_s": in_runs, "outside_fraction": 1 - in_runs / wall, "report_s": report_s,
            "start_up_s": start_up}


def run(duration_s: float = 30.0) -> dict:
    from ..canbus.wait import SUGGESTED_SPIN_S
    from ..fmu import ensure_built
    from ..sweep.runner import default_workers

    ensure_built()
    figures = {}
    for label, spin in (("no spin (default)", 0.0), (f"spin {1e3 * SUGGESTED_SPIN_S:g} ms", SUGGESTED_SPIN_S)):
        rows = [measure(w, spin, duration_s) for w in WORKERS]
        best = max(r["aggregate"] for r in rows)
        for r in rows:
            errors = f", {r['errors']} errors" if r["errors"] else ""
            print(f"sweep  {label:17s} {r['workers']} workers: {RUNS} x {duration_s:g} s in {r['wall_s']:5.1f} s -> "
                  f"aggregate {r['aggregate']:5.1f} sim s/wall s ({r['aggregate'] / rows[0]['aggregate']:.2f}x of 1 "
                  f"worker, {100 * r['aggregate'] / best:3.0f} % of the best), per run {r['per_run_rtf']:5.1f}x real "
                  f"time{errors}", flush=True)
        figures[label] = rows
    print(f"sweep  default workers on this machine: {default_workers()}")
    figures["overhead"] = overhead()
    return figures


if __name__ == "__main__":
    run(*(float(a) for a in sys.argv[1:2]))
