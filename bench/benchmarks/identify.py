"""``bench benchmark identify``: four keys from one 480 s ball log, and the coverage of the intervals.

``run()`` makes a ball log with known off-nominal values (:data:`TRUTH`, a bench run through
:mod:`bench.api`; its wall time is printed apart), then fits the four keys from the ball's own
values and prints the wall time of the fit, the FMU steps per second, the evaluations, and each
estimate against the truth.  ``coverage(seeds)`` (``python -m bench.benchmarks.identify coverage
N [DURATION_S]``) makes N shortened logs with the same truth and different seeds, fits each and
prints the fraction of 95 % intervals that hold the truth.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Mapping, Sequence

#: The robot that made the logs: off the shipped ball's values in four keys.
TRUTH: Mapping[str, float] = {"pool.mass.buoyancy_N": 1.5, "pool.mass.com_y_m": -0.005, "plant.K_f": 4.5e-6,
                              "plant.tether_bias": 0.15}


def known_log(out: Path, truth: Mapping[str, float], seed: int, duration_s: float | None = None,
              scenario: str = "ball") -> Path:
    """A bench run of ``scenario`` with the keys of ``truth`` set (its telemetry.csv)."""
    from bench import api

    overrides = dict(truth)
    if duration_s is not None:
        overrides["scenario.duration_s"] = duration_s
    result = api.run(api.load(scenario, overrides), out=out, seed=seed, report=False)
    if result.verdict == "error":
        raise RuntimeError(f"the run that makes the log failed: {result.summary.get('error')}")
    return out / "telemetry.csv"


def fit(logs: Sequence[Path], keys: Sequence[str], workers: int = 2, scenario: str = "ball",
        progress=None) -> dict:
    """identify.json's document for ``keys`` fitted to ``logs``, from the scenario's own values."""
    from bench import api, params
    from bench.fmu import ensure_built
    from bench.recorded.identify import Problem, identify
    from bench.recorded.keys import fit_keys
    from bench.recorded.recording import from_telemetry
    from bench.telemetry import Telemetry
    from bench.scenario.loader import read_document
    from bench.scenario.resolve import resolve_scenario
    from bench.sweep.engines import engine

    path = resolve_scenario(scenario)
    s = api.load(path)
    esc = params.load().values("esc")
    power = s.pool.get("power")
    recs = tuple(from_telemetry(Telemetry.load(log), esc, (power, esc) if power else None) for log in logs)
    problem = Problem(recs, read_document(path), str(path), tuple(keys), 2.0, str(ensure_built()))
    with engine(None, workers) as pool:
        return identify(problem, fit_keys(s, keys), pool, progress=progress or (lambda line: None))


def run(workers: int = 2) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-identify-") as tmp:
        t0 = time.perf_counter()
        log = known_log(Path(tmp) / "log", TRUTH, seed=7)
        made = time.perf_counter() - t0
        doc = fit([log], list(TRUTH), workers)
    opt = doc["optimizer"]
    print(f"identify: 4 keys from one ball log ({made:.0f} s to make it), {workers} workers")
    print(f"  wall time {opt['wall_time_s']:.1f} s, {opt['evaluations']} evaluations, {opt['fmu_steps']} FMU steps, "
          f"{opt['fmu_steps'] / opt['wall_time_s']:.0f} FMU steps/s (all workers)")
    for key, truth in TRUTH.items():
        p = doc["parameters"][key]
        if p["identifiable"]:
            print(f"  {key:24s} truth {truth:<10.4g} fit {p['value']:<10.4g} 95 % [{p['ci95'][0]:.4g}, "
                  f"{p['ci95'][1]:.4g}]  {'holds' if p['ci95'][0] <= truth <= p['ci95'][1] else 'MISSES'} the truth")
        else:
            print(f"  {key:24s} not identifiable: {p['reason']}")
    return doc


def coverage(seeds: int = 10, duration_s: float = 120.0, keys: Sequence[str] = ("pool.mass.buoyancy_N", "plant.K_f"),
             workers: int = 2) -> float:
    """The fraction of 95 % intervals holding the truth over ``seeds`` logs of ``duration_s``."""
    held = total = 0
    with tempfile.TemporaryDirectory(prefix="bench-coverage-") as tmp:
        for seed in range(1, seeds + 1):
            log = known_log(Path(tmp) / f"seed{seed}", {k: TRUTH[k] for k in keys}, seed, duration_s)
            doc = fit([log], keys, workers)
            for key in keys:
                p = doc["parameters"][key]
                inside = p["identifiable"] and p["ci95"][0] <= TRUTH[key] <= p["ci95"][1]
                held, total = held + inside, total + 1
                print(f"seed {seed:2d} {key:24s} truth {TRUTH[key]:<9.4g} "
                      + (f"fit {p['value']:<10.4g} [{p['ci95'][0]:.4g}, {p['ci95'][1]:.4g}] "
                         f"{'in' if inside else 'OUT'}" if p["identifiable"] else "not identifiable"), flush=True)
    print(f"coverage: {held} of {total} 95 % intervals hold the truth ({held / total:.0%}), "
          f"{seeds} logs of {duration_s:g} s")
    return held / total


if __name__ == "__main__":
    if sys.argv[1:2] == ["coverage"]:
        coverage(int(sys.argv[2]) if len(sys.argv) > 2 else 10, float(sys.argv[3]) if len(sys.argv) > 3 else 120.0)
    else:
        run()
