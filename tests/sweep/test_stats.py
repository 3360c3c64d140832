"""Requirements over a sweep, computed by hand on small tables: the Wilson lower bound, the p95."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bench.sweep.stats import Requirement, quantile, wilson_interval


def _run(verdict: str, depth: float | None, scenario: str = "ball") -> dict:
    bounds = [] if depth is None else [{"name": "depth RMS error", "passed": depth <= 0.0432}]
    metrics = {} if depth is None else {"rmse_depth_m": depth}
    return {"scenario": scenario, "verdict": verdict, "bounds": bounds, "metrics": metrics}


def test_wilson_interval_by_hand():
    # 9 of 10 at 95 %: z = 1.959964, p = 0.9
    z = 1.959964
    centre = (0.9 + z * z / 20) / (1 + z * z / 10)
    half = z / (1 + z * z / 10) * math.sqrt(0.9 * 0.1 / 10 + z * z / 400)
    low, high = wilson_interval(9, 10, 0.95)
    assert low == pytest.approx(centre - half, abs=1e-6) and low == pytest.approx(0.5958, abs=1e-4)
    assert high == pytest.approx(centre + half, abs=1e-6) and high == pytest.approx(0.9821, abs=1e-4)
    # 6 of 6 (the smoke sweep): (1 + z^2/12 - z^2/12) / (1 + z^2/6) = 1 / (1 + z^2/6)
    assert wilson_interval(6, 6, 0.95)[0] == pytest.approx(1 / (1 + z * z / 6), abs=1e-6)
    assert wilson_interval(0, 0, 0.95) == (0.0, 1.0)


def test_quantile_is_the_nearest_rank():
    values = [float(v) for v in range(20, 0, -1)]            # 20 .. 1
    assert quantile(values, 0.95) == 19.0                     # ceil(0.95 * 20) = 19th smallest
    assert quantile(values, 0.5) == 10.0
    assert quantile([3.0, 1.0, 2.0], 0.95) == 3.0             # ceil(2.85) = 3rd
    assert quantile(values, 0.95) == np.quantile(values, 0.95, method="inverted_cdf")


def test_pass_rate_is_judged_on_the_lower_wilson_bound():
    # 10 runs: 9 pass the depth bound, 1 fails it; the lower bound 0.5958 is under 0.9
    runs = [_run("pass", 0.03)] * 9 + [_run("fail", 0.06)]
    q = Requirement("depth", bound="depth RMS error", pass_rate_min=0.9, confidence=0.95).evaluate(runs)
    assert (q["passed_runs"], q["n"], q["value"]) == (9, 10, 0.9)
    assert q["ci"][0] == pytest.approx(0.5958, abs=1e-4)
    assert q["passed"] is False                               # 90 % observed, not shown at 95 %
    assert Requirement("depth", bound="depth RMS error", pass_rate_min=0.55).evaluate(runs)["passed"] is True


def test_a_run_that_aborted_counts_against_both_kinds():
    finished = [_run("pass", d) for d in np.linspace(0.01, 0.019, 19)]    # p95 over 19 of them: 0.019
    p95 = Requirement("p95", metric="rmse_depth_m", statistic="p95", side="max", limit=0.05)
    assert p95.evaluate(finished)["value"] == pytest.approx(0.019)       # ceil(0.95 * 19) = ceil(18.05): the 19th
    table = finished + [_run("error", None)]                              # 20 runs, one without the metric
    q = p95.evaluate(table)
    assert q["n"] == 20 and q["value"] == pytest.approx(0.019) and q["passed"]   # rank 19 of 20: the largest finite
    q = p95.evaluate(table + [_run("error", None)])                                # 21 runs: rank 20 is an error
    assert q["value"] is None and q["passed"] is False
    rate = Requirement("verdict", pass_rate_min=0.5).evaluate(table)
    assert rate["passed_runs"] == 19 and rate["n"] == 20


def test_a_requirement_can_take_the_runs_of_one_scenario():
    runs = [_run("pass", 0.01, "ball")] * 5 + [_run("fail", 0.09, "bottle")] * 5
    mean = Requirement("mean", metric="rmse_depth_m", scenario="ball", statistic="mean", side="max", limit=0.02)
    assert mean.evaluate(runs)["n"] == 5 and mean.evaluate(runs)["passed"]
    assert not Requirement("mean", metric="rmse_depth_m", statistic="mean", side="max",
                           limit=0.02).evaluate(runs)["passed"]
