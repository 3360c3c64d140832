"""Benchmark of the plant FMU through fmpy: ``python -m bench.benchmarks.fmu [seconds]``.

Steps the FMI 2.0 FMU at the bench's 100 Hz communication rate (10 ms steps) with
the default 1 ms internal RK4 step (10 RK4 steps per communication step), as the
co-simulation master does: new rotor speeds, one step, read every output.  Prints
and returns steps per second and the real-time factor (simulated / wall time), for
the whole loop (mean, and the best 1 s chunk: what an unloaded machine gives) and
for ``do_step`` alone.  Target: >= 1,000x real time, i.e. at most
10 us per 10 ms step with the fmpy overhead included.
"""
from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

from bench.fmu import Payload, Plant, ensure_built

H_S = 0.01   # communication step, s


def run(seconds: float = 600.0) -> dict:
    """Simulate `seconds` of a manoeuvring robot (payload attached half-way); print and return figures."""
    steps = max(1, round(seconds / H_S))
    path = ensure_built()
    payload = Payload(mass_kg=0.77, volume_m3=0.00075, position_b_m=(0.0, 0.02, 0.25))
    # a slow dive onto the floor with rotating differential thrust (roll, pitch and yaw moments)
    speeds = [[600.0 + 200.0 * math.sin(2 * math.pi * k * H_S / 7.0 + i * math.pi / 2) for i in range(4)]
              for k in range(700)]
    chunk = 100                                        # 1 s of simulated time
    loop, bare = [], []
    with Plant(path, start={"z": 1.0}) as plant:
        for k0 in range(0, steps, chunk):
            t0 = time.perf_counter()
            for k in range(k0, min(k0 + chunk, steps)):
                plant.set_rotor_speeds(speeds[k % 700])
                if k == steps // 2:
                    plant.set_payload(payload)
                plant.do_step(H_S)
                plant.outputs
            loop.append((time.perf_counter() - t0) / (min(k0 + chunk, steps) - k0))
        for k0 in range(0, steps, chunk):
            t0 = time.perf_counter()
            for _ in range(min(chunk, steps - k0)):
                plant.do_step(H_S)
            bare.append((time.perf_counter() - t0) / min(chunk, steps - k0))
    mean_loop, mean_step = float(np.mean(loop)), float(np.mean(bare))
    result = {
        "simulated_s": steps * H_S,
        "communication_step_s": H_S,
        "internal_step_s": 1e-3,
        "loop_steps_per_s": 1.0 / mean_loop,
        "loop_us_per_step": mean_loop * 1e6,
        "loop_real_time_factor": H_S / mean_loop,
        "loop_best_us_per_step": min(loop) * 1e6,
        "loop_best_real_time_factor": H_S / min(loop),
        "do_step_us_per_step": mean_step * 1e6,
        "do_step_real_time_factor": H_S / mean_step,
    }
    print(f"plant FMU, {result['simulated_s']:g} s simulated at 10 ms steps (1 ms RK4 inside):")
    print(f"  set rotor speeds + do_step + outputs: {result['loop_us_per_step']:.2f} us/step, "
          f"{result['loop_steps_per_s']:,.0f} steps/s, {result['loop_real_time_factor']:,.0f}x real time "
          f"(best 1 s: {result['loop_best_us_per_step']:.2f} us/step, {result['loop_best_real_time_factor']:,.0f}x)")
    print(f"  do_step alone:                        {result['do_step_us_per_step']:.2f} us/step, "
          f"{result['do_step_real_time_factor']:,.0f}x real time")
    return result


if __name__ == "__main__":
    figures = run(float(sys.argv[1]) if len(sys.argv) > 1 else 600.0)
    print(json.dumps(figures))
