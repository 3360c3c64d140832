"""A bench step against its floor: ``bench benchmark step``.

The floor is :mod:`bench.benchmarks.pingpong`: bare python-can lockstep between two processes on
the same kind of bus, 3 CAN FD frames out and 1 back per step, importing nothing of the bench.  A
bench step is the loop's wall time per 10 ms step of a short ball run (the real controller process,
start-up and report excluded).  Both are measured in each pass, one after the other, so that the
machine's load falls on both; the ratio of each pass is printed, and the least of them, as the
estimate (a shared machine only ever adds time).
"""
from __future__ import annotations

import os
import statistics

from . import pingpong
from .run import run as bench_run


def measure(passes: int = 3, duration_s: float = 20.0, scenario: str = "ball") -> dict:
    """``passes`` pairs (ping-pong, bench run of ``duration_s``); per-step figures in us and their ratios."""
    pairs = []
    for _ in range(passes):
        floor_us = pingpong.measure(steps=round(duration_s * 100)) * 1e6
        figures = bench_run(scenario, quiet=True, duration_s=duration_s)
        step_us = 1e6 / figures["steps_per_s"]
        pairs.append({"floor_us": floor_us, "step_us": step_us, "ratio": step_us / floor_us,
                      "frames_per_step": figures["frames_per_step"]})
    ratios = [p["ratio"] for p in pairs]
    return {"passes": pairs, "ratio": min(ratios), "ratio_median": statistics.median(ratios),
            "step_us": min(p["step_us"] for p in pairs), "floor_us": min(p["floor_us"] for p in pairs),
            "load": os.getloadavg()[0]}


def run(passes: int = 3, duration_s: float = 20.0) -> dict:
    figures = measure(passes, duration_s)
    each = ", ".join(f"{p['step_us']:.0f}/{p['floor_us']:.0f} us = {p['ratio']:.2f}x" for p in figures["passes"])
    print(f"step  ball, {duration_s:g} s per pass: a bench step against the ping-pong floor (3 CAN FD frames out, "
          f"1 back) in the same pass: {each}; least {figures['ratio']:.2f}x (target <= 2x), "
          f"load average {figures['load']:.1f}", flush=True)
    return figures
