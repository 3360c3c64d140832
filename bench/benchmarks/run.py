"""End-to-end benchmark: the ball procedure through the real controller process and real frames.

``bench benchmark run`` (or ``python -m bench.benchmarks.run [SCENARIO]``) prints the
real-time factor of the co-simulation loop (start-up and reports excluded), the
whole command's, steps/s and frames per step.
"""
from __future__ import annotations

import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path


def run(scenario: str = "ball", profile: str | None = None, quiet: bool = False) -> dict:
    """One run of ``scenario`` (its own ``[scenario].profile`` unless ``profile``); its figures."""
    from ..scenario.resolve import resolve_scenario
    from ..cosim.runner import RunOptions, run_scenario
    from ..scenario.loader import load

    s = load(resolve_scenario(scenario), overrides={"scenario.profile": profile} if profile else ())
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


def pool_cost(scenario: str = "ball") -> dict:
    """What the pool's models cost: the same scenario and seed with ``profile = "pool"`` and
    ``"ideal"`` (every [pool.*] model off), the bench's microseconds per step outside the lockstep
    wait and the whole step, and the difference as a share of the ideal step (issue 12's budget:
    under 10 %).  Run on a quiet machine: the figures are wall-clock ones."""
    ideal, pool = run(scenario, "ideal", quiet=True), run(scenario, "pool", quiet=True)
    step = {name: 1e6 / f["steps_per_s"] for name, f in (("ideal", ideal), ("pool", pool))}
    cost = pool["bench_us_per_step"] - ideal["bench_us_per_step"]
    figures = {"scenario": scenario, "ideal_step_us": step["ideal"], "pool_step_us": step["pool"],
               "ideal_bench_us": ideal["bench_us_per_step"], "pool_bench_us": pool["bench_us_per_step"],
               "pool_cost_us": cost, "pool_cost_pct_of_step": 100.0 * (step["pool"] - step["ideal"]) / step["ideal"],
               "ideal_real_time_factor": ideal["loop_real_time_factor"],
               "pool_real_time_factor": pool["loop_real_time_factor"]}
    print(f"pool {scenario}: a step costs {step['ideal']:.0f} us ideal, {step['pool']:.0f} us with the pool "
          f"({figures['pool_cost_pct_of_step']:+.1f} %; target < 10 %); the bench's own work outside the "
          f"lockstep wait {ideal['bench_us_per_step']:.0f} -> {pool['bench_us_per_step']:.0f} us "
          f"({cost:+.0f} us: the [pool.*] forces and sensors); real time x{ideal['loop_real_time_factor']:.1f} "
          f"-> x{pool['loop_real_time_factor']:.1f}")
    return figures


if __name__ == "__main__":
    run(*sys.argv[1:2])
