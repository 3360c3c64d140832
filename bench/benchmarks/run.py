"""End-to-end benchmark: the ball procedure through the real controller process and real frames.

``bench benchmark run`` (or ``python -m bench.benchmarks.run [SCENARIO]``) prints the
real-time factor of the co-simulation loop (start-up and reports excluded), the
whole command's, steps/s and frames per step.
"""
from __future__ import annotations

import contextlib
import io
import math
import sys
import tempfile
import time
from pathlib import Path


def run(scenario: str = "ball", profile: str | None = None, quiet: bool = False,
        duration_s: float | None = None) -> dict:
    """One run of ``scenario`` (its own ``[scenario].profile`` unless ``profile``, its own duration
    unless ``duration_s``); its figures."""
    from ..scenario.resolve import resolve_scenario
    from ..cosim.runner import RunOptions, run_scenario
    from ..scenario.loader import load

    overrides = {"scenario.profile": profile} if profile else {}
    if duration_s is not None:
        overrides["scenario.duration_s"] = duration_s
    s = load(resolve_scenario(scenario), overrides=overrides)
    with tempfile.TemporaryDirectory(prefix="bench-run-") as tmp:
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
            outcome = run_scenario(s, RunOptions(out_dir=Path(tmp), progress=False, report=False))
        total = time.perf_counter() - t0
    summary = outcome.summary
    counters = summary["counters"]
    steps = round(summary["sim_time_s"] / s.info.step_s)
    loop = counters.get("loop_wall_s") or float("nan")
    figures = {
        "scenario": s.name,
        "sim_time_s": summary["sim_time_s"],
        "loop_wall_s": loop,
        "loop_real_time_factor": summary["sim_time_s"] / loop,
        "command_wall_s": round(total, 2),
        "steps_per_s": steps / loop,
        "frames_per_step": (counters.get("frames_received", 0)) / max(steps, 1),
        "bench_us_per_step": (loop - counters.get("lockstep_wait_wall_s", 0.0)) / max(steps, 1) * 1e6,
        "bench_cpu_us_per_step": counters.get("loop_cpu_s", math.nan) / max(steps, 1) * 1e6,
        "lockstep_wait_us_per_step": counters.get("lockstep_wait_wall_s", 0.0) / max(steps, 1) * 1e6,
        "verdict": summary["verdict"],
        "profile": s.info.profile,
    }
    if quiet:
        return figures
    print(f"run  {s.name}: {figures['sim_time_s']:.0f} s simulated in {loop:.1f} s of loop "
          f"-> {figures['loop_real_time_factor']:.1f}x real time, {figures['steps_per_s']:.0f} steps/s, "
          f"{figures['frames_per_step']:.1f} frames/step on the bus; whole command {total:.1f} s "
          f"(verdict {summary['verdict']})")
    print(f"run  per step: {1e6 / figures['steps_per_s']:.0f} us; outside the lockstep wait "
          f"{figures['bench_us_per_step']:.0f} us (the sample out, the plant step, the pilot), in it "
          f"{figures['lockstep_wait_us_per_step']:.0f} us (the bench reads and logs its echoes and the "
          f"controller's frames, formats telemetry, and idles until the answer is there)")
    return figures


def pool_cost(scenario: str = "ball", pairs: int = 3) -> dict:
    """What the pool's models cost: the same scenario and seed with ``profile = "ideal"`` (every
    [pool.*] model off) and ``"pool"``, ``pairs`` times, alternated so that a change in the machine's
    load falls on both.  The measure is the bench process's CPU time per step (the models are its
    work; the wall clock also counts the scheduler and the controller's process), and the estimate the
    least of each profile's runs (a shared machine only ever adds time), as a share of the ideal
    step's least wall time (the budget: under 10 %); each pair's difference shows the spread."""
    runs: dict[str, list[dict]] = {"ideal": [], "pool": []}
    for _ in range(pairs):
        for profile in runs:
            runs[profile].append(run(scenario, profile, quiet=True))

    def least(profile: str, key: str) -> float:
        return min(f[key] for f in runs[profile])

    step = {p: min(1e6 / f["steps_per_s"] for f in runs[p]) for p in runs}
    cpu = {p: least(p, "bench_cpu_us_per_step") for p in runs}
    cost = cpu["pool"] - cpu["ideal"]
    figures = {"scenario": scenario, "pairs": pairs, "ideal_step_us": step["ideal"], "pool_step_us": step["pool"],
               "ideal_cpu_us": cpu["ideal"], "pool_cpu_us": cpu["pool"], "pool_cost_us": cost,
               "pool_cost_pct_of_step": 100.0 * cost / step["ideal"],
               "pool_cpu_deltas_us": [p["bench_cpu_us_per_step"] - i["bench_cpu_us_per_step"]
                                      for i, p in zip(runs["ideal"], runs["pool"])],
               "ideal_real_time_factor": max(f["loop_real_time_factor"] for f in runs["ideal"]),
               "pool_real_time_factor": max(f["loop_real_time_factor"] for f in runs["pool"])}
    deltas = ", ".join(f"{d:+.0f}" for d in figures["pool_cpu_deltas_us"])
    print(f"pool {scenario}: {pairs} pairs, the least of each: a step costs {step['ideal']:.0f} us ideal, "
          f"{step['pool']:.0f} us with the pool (wall clock); the bench's CPU time {cpu['ideal']:.0f} -> "
          f"{cpu['pool']:.0f} us per step ({cost:+.0f} us: the [pool.*] forces and sensors; pair by pair "
          f"{deltas} us), {figures['pool_cost_pct_of_step']:+.1f} % of the ideal step (target < 10 %); "
          f"real time x{figures['ideal_real_time_factor']:.1f} -> x{figures['pool_real_time_factor']:.1f}")
    return figures


if __name__ == "__main__":
    run(*sys.argv[1:2])
