"""``bench benchmark``: the figures that say what many runs cost, in one table.

* start-up: the whole ``bench run`` of a 1 s scenario, without and with its report, and its split
  (:mod:`bench.benchmarks.startup`);
* the step against its floor, a bare python-can ping-pong in the same pass (:mod:`bench.benchmarks.step`);
* the share of ``bench sweep sweeps/smoke.toml``'s wall time spent in the runs' loops;
* parallel scaling: the aggregate simulated seconds per wall second of 4 runs at once against 1 run.

Each figure is printed with what it is measured against; the machine's load average closes the table
(on a shared machine the wall-clock figures grow with it, the ratios much less).
"""
from __future__ import annotations

import contextlib
import io
import os
import platform
import tempfile
import time
from pathlib import Path

from . import startup, step
from .sweep import measure as sweep_measure

SMOKE = Path(__file__).resolve().parents[2] / "sweeps" / "smoke.toml"


def smoke_share() -> dict:
    """``bench sweep sweeps/smoke.toml`` (default workers): its wall time and the loops' share of it."""
    from ..sweep.runner import SweepOptions, default_workers, loop_share, run_sweep
    from ..sweep.spec import load

    workers = default_workers()
    with tempfile.TemporaryDirectory(prefix="bench-smoke-") as tmp:
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            outcome = run_sweep(load(SMOKE), SweepOptions(out_dir=Path(tmp) / "out", workers=workers, progress=False))
        wall = time.perf_counter() - t0
    runs = outcome.doc["runs"]
    return {"wall_s": wall, "runs": len(runs), "workers": workers, "share": loop_share(runs, workers, wall)}


def scaling(duration_s: float = 20.0, parallel: int = 4) -> dict:
    """Aggregate simulated s per wall s of ``parallel`` runs at once against one run alone."""
    one = sweep_measure(1, None, duration_s, runs=1)
    many = sweep_measure(parallel, None, duration_s, runs=parallel)
    return {"one": one["aggregate"], "many": many["aggregate"], "parallel": parallel,
            "ratio": many["aggregate"] / one["aggregate"]}


def rows(start: dict, steps: dict, smoke: dict, scale: dict) -> list[tuple[str, str, str]]:
    """The table: (figure, value, what it is against)."""
    share = smoke["share"]
    return [
        ("start-up: bench run, 1 s scenario, --no-report", f"{start['whole command, --no-report']:.2f} s",
         "target <= 1.0 s on an idle machine"),
        ("  its CPU time (bench and controller)", f"{start['its CPU time (both processes)']:.2f} s", ""),
        ("  interpreter and imports / scenario / FMU",
         f"{start['interpreter and imports']:.2f} / {start['scenario']:.2f} / {start['FMU']:.2f} s", ""),
        ("  controller ready / first step / teardown",
         f"{start['controller ready']:.2f} / {start['first step']:.3f} / {start['teardown']:.2f} s",
         f"controller ready {start['controller ready after its start']:.2f} s after its start"),
        ("start-up with the report", f"{start['whole command, with the report']:.2f} s",
         f"target <= 2 s; the report {start['report']:.2f} s"),
        ("step (10 ms of simulated time)", f"{steps['step_us']:.0f} us", "least of the passes"),
        ("step against the ping-pong floor", f"{steps['ratio']:.2f}x",
         f"floor {steps['floor_us']:.0f} us in the same pass; target <= 2x, stretch 1.5x"),
        ("  the bench's CPU time per step", f"{steps['cpu_us']:.0f} us",
         f"the ping-pong's leading side {steps['floor_cpu_us']:.0f} us ({steps['cpu_ratio']:.2f}x)"),
        ("sweeps/smoke.toml: the runs' loops", "n/a" if share is None else f"{100 * share:.0f} %",
         f"of {smoke['workers']} workers x {smoke['wall_s']:.1f} s; target >= 60 %"),
        (f"parallel: {scale['parallel']} runs at once against 1", f"{scale['ratio']:.2f}x",
         f"aggregate {scale['many']:.1f} against {scale['one']:.1f} sim s per wall s"),
    ]


def format_table(table: list[tuple[str, str, str]], load: float) -> str:
    """The rows as a Markdown table, the machine and its load average below."""
    lines = ["| figure | value | against |", "|---|---|---|"]
    lines += [f"| {name} | {value} | {against} |" for name, value, against in table]
    lines.append("")
    lines.append(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
                 f"load average {load:.1f} at the end")
    return "\n".join(lines)


def run() -> dict:
    start = startup.measure()
    steps = step.measure()
    smoke = smoke_share()
    scale = scaling()
    table = rows(start, steps, smoke, scale)
    print(format_table(table, os.getloadavg()[0]), flush=True)
    return {"startup": start, "step": steps, "smoke": smoke, "scaling": scale}
