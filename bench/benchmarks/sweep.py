"""Runs sharing a machine: the same 8 short runs with 1, 2, 4 and 8 workers.

``bench benchmark sweep`` (or ``python -m bench.benchmarks.sweep [DURATION_S]``)
prints, for each worker count, the aggregate throughput (simulated seconds per
wall second, summed over the runs, start-up included) and the median per-run
real-time factor, once with the lockstep spin always on (the single-run
setting: what collapses when runs outnumber cores) and once with the sweep's
policy (:func:`bench.sweep.runner.spin_for`: the spin only while every
lockstep process has a core).  Reports are off: the runs only.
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


def _sweep_file(folder: Path, duration_s: float) -> Path:
    descent = Path(__file__).resolve().parents[2] / "sweeps" / "descent.toml"
    path = folder / "bench-sweep.toml"
    path.write_text(f'[sweep]\nname = "benchmark"\nscenarios = ["{descent}"]\nseed = 1\nseeds = {RUNS}\n'
                    f'reports = false\n[set]\n"scenario.duration_s" = {duration_s}\n')
    return path


def measure(workers: int, spin_s: float | None, duration_s: float) -> dict:
    from ..sweep.runner import SweepOptions, run_sweep
    from ..sweep.spec import load

    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        sweep = load(_sweep_file(Path(tmp), duration_s))
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            outcome = run_sweep(sweep, SweepOptions(out_dir=Path(tmp) / "out", workers=workers, progress=False,
                                                    spin_s=spin_s))
        wall = time.perf_counter() - t0
    runs = outcome.doc["runs"]
    sim = sum(r["sim_time_s"] or 0.0 for r in runs)
    return {"workers": workers, "wall_s": wall, "aggregate": sim / wall, "errors": outcome.doc["counts"]["error"],
            "per_run_rtf": statistics.median(r["real_time_factor"] or 0.0 for r in runs),
            "run_wall_s": sum(r["wall_time_s"] for r in runs)}


def run(duration_s: float = 30.0) -> dict:
    from ..canbus.wait import DEFAULT_SPIN_S
    from ..fmu import ensure_built
    from ..sweep.runner import default_workers

    ensure_built()
    figures = {}
    for label, spin in (("spin always on", DEFAULT_SPIN_S), ("sweep policy", None)):
        rows = [measure(w, spin, duration_s) for w in WORKERS]
        best = max(r["aggregate"] for r in rows)
        for r in rows:
            print(f"sweep  {label:14s} {r['workers']} workers: {RUNS} x {duration_s:g} s in {r['wall_s']:5.1f} s -> "
                  f"aggregate {r['aggregate']:5.1f} sim s/wall s ({r['aggregate'] / rows[0]['aggregate']:.2f}x of 1 "
                  f"worker, {100 * r['aggregate'] / best:3.0f} % of the best), per run {r['per_run_rtf']:5.1f}x real "
                  f"time" + (f", {r['errors']} errors" if r["errors"] else ""))
        figures[label] = rows
    print(f"sweep  default workers on this machine: {default_workers()}")
    return figures


if __name__ == "__main__":
    run(*(float(a) for a in sys.argv[1:2]))
