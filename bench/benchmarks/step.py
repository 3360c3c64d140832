"""A bench step against its floor: ``bench benchmark step``.

The floor is :mod:`bench.benchmarks.pingpong`: bare python-can lockstep between two processes on
the same kind of bus, 3 CAN FD frames out and 1 back per step, importing nothing of the bench.  A
bench step is the loop's wall time per 10 ms step of a short ball run (the real controller process,
start-up and report excluded).  Both are measured in each pass, one after the other, so that the
machine's load falls on both; the ratio of each pass is printed, and the least of them, as the
estimate (a shared machine only ever adds time).  With them, the CPU time per step of the bench
process against the ping-pong's leading side, which a loaded machine inflates much less than the
wall clock.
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
        floor_s, floor_cpu_s = pingpong.measure(steps=round(duration_s * 100))
        figures = bench_run(scenario, quiet=True, duration_s=duration_s)
        step_us = 1e6 / figures["steps_per_s"]
        pairs.append({"floor_us": floor_s * 1e6, "step_us": step_us, "ratio": step_us / (floor_s * 1e6),
                      "floor_cpu_us": floor_cpu_s * 1e6, "cpu_us": figures["bench_cpu_us_per_step"],
                      "cpu_ratio": figures["bench_cpu_us_per_step"] / (floor_cpu_s * 1e6),
                      "frames_per_step": figures["frames_per_step"]})
    ratios = [p["ratio"] for p in pairs]
    least = min(pairs, key=lambda p: p["ratio"])
    return {"passes": pairs, "ratio": least["ratio"], "ratio_median": statistics.median(ratios),
            "step_us": least["step_us"], "floor_us": least["floor_us"],
            "cpu_ratio": min(p["cpu_ratio"] for p in pairs), "cpu_us": min(p["cpu_us"] for p in pairs),
            "floor_cpu_us": min(p["floor_cpu_us"] for p in pairs), "load": os.getloadavg()[0]}


def run(passes: int = 3, duration_s: float = 20.0) -> dict:
    figures = measure(passes, duration_s)
    each = ", ".join(f"{p['step_us']:.0f}/{p['floor_us']:.0f} us = {p['ratio']:.2f}x" for p in figures["passes"])
    print(f"step  ball, {duration_s:g} s per pass: a bench step against the ping-pong floor (3 CAN FD frames out, "
          f"1 back) in the same pass: {each}; least {figures['ratio']:.2f}x (target <= 2x); the bench process's "
          f"CPU time per step {figures['cpu_us']:.0f} us against the ping-pong's leading side's "
          f"{figures['floor_cpu_us']:.0f} us ({figures['cpu_ratio']:.2f}x), load average {figures['load']:.1f}",
          flush=True)
    return figures
