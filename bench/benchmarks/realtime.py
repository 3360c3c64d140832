"""Real-time benchmark: ``bench benchmark realtime`` runs the ball's first minute with ``--realtime``.

The shipped controller, the emulated ESCs, 60 s on the wall clock; prints the step
jitter (lateness behind the absolute deadline k h: p50, p99, max) and the missed
deadlines (a step later than h) that summary.json reports.  A figure to read on a
quiet machine, never a timed test.
"""
from __future__ import annotations

import dataclasses
import sys
import tempfile
from pathlib import Path


def run(scenario: str = "ball", duration_s: float = 60.0) -> dict:
    from ..cosim.runner import RunOptions, run_scenario
    from ..scenario.loader import load
    from ..scenario.resolve import resolve_scenario

    s = load(resolve_scenario(scenario))
    s = dataclasses.replace(s, info=dataclasses.replace(s.info, duration_s=min(duration_s, s.info.duration_s)))
    with tempfile.TemporaryDirectory(prefix="bench-realtime-") as tmp:
        outcome = run_scenario(s, RunOptions(out_dir=Path(tmp), realtime=True, progress=False, report=False))
    rt = outcome.summary["realtime"] or {}
    figures = {
        "scenario": s.name, "sim_time_s": outcome.summary["sim_time_s"], "error": outcome.summary["error"],
        "steps": rt.get("steps"), "missed_deadlines": rt.get("missed_deadlines"),
        **{f"{key[:-2]}_ms": round(1e3 * rt[key], 3) for key in ("jitter_p50_s", "jitter_p99_s", "jitter_max_s")
           if key in rt},
        "controller_commands": outcome.summary["counters"].get("commands_received"),
    }
    print("realtime: " + "  ".join(f"{k} {v}" for k, v in figures.items()))
    return figures


if __name__ == "__main__":
    run(*sys.argv[1:2])
