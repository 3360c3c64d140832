"""Verdicts over a whole sweep: pass rates judged on the Wilson lower bound, metric statistics.

A pass-rate requirement holds when the lower end of the Wilson score interval
of the observed pass rate, at the requirement's confidence (two-sided), is at
least ``pass_rate_min``: with 48 passes of 50 runs the rate is 96 % and the 95 %
interval 86.5-98.9 %, so ``pass_rate_min = 0.9`` fails: 50 runs do not show it
(192 of 200, 92.3-98.0 %, do).
A statistic requirement (``p95_max = 0.05``) compares a statistic of one metric
over the runs with its limit; a run without the metric (it aborted, or the
metric was undefined) counts as the worst value (+inf under a ``_max``, -inf
over a ``_min``), never as a good one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist
from typing import Callable, Sequence


def wilson_interval(passed: int, n: int, confidence: float) -> tuple[float, float]:
    """The two-sided Wilson score interval of a proportion ``passed / n``."""
    if n <= 0:
        return 0.0, 1.0
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = passed / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def quantile(values: Sequence[float], q: float) -> float:
    """The nearest-rank ``q`` quantile: the smallest value that at least ``q`` of the values do not exceed.

    ``numpy.quantile(values, q, method="inverted_cdf")``; exact with infinite values.
    """
    if not values:
        return math.nan
    ordered = sorted(values)
    rank = max(1, math.ceil(q * len(ordered) - 1e-12))
    return ordered[rank - 1]


def _mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values) if values else math.nan


#: ``<name>_max`` / ``<name>_min`` keys of a requirement -> the statistic.
STATISTICS: dict[str, Callable[[Sequence[float]], float]] = {
    "p50": lambda v: quantile(v, 0.50), "p90": lambda v: quantile(v, 0.90),
    "p95": lambda v: quantile(v, 0.95), "p99": lambda v: quantile(v, 0.99),
    "mean": _mean, "max": lambda v: max(v) if v else math.nan, "min": lambda v: min(v) if v else math.nan,
}


@dataclass(frozen=True)
class Requirement:
    """One ``[[require]]`` of a sweep file.

    Either a pass rate (``pass_rate_min``, of the bound ``bound`` or, without
    it, of the runs' verdicts) or a statistic of ``metric`` against ``limit``
    (``statistic`` a key of :data:`STATISTICS`, ``side`` "max" or "min").
    ``scenario`` restricts it to the runs of one base scenario.
    """

    name: str
    bound: str | None = None
    metric: str | None = None
    scenario: str | None = None
    pass_rate_min: float | None = None
    confidence: float = 0.95
    statistic: str | None = None
    side: str = "max"
    limit: float | None = None

    def evaluate(self, runs: Sequence[dict]) -> dict:
        """The requirement's result over the run records of a sweep (see results.py)."""
        runs = [r for r in runs if self.scenario is None or r["scenario"] == self.scenario]
        if self.pass_rate_min is not None:
            return self._pass_rate(runs)
        return self._statistic(runs)

    def _passed(self, run: dict) -> bool:
        if self.bound is None:
            return run["verdict"] == "pass"
        return any(b["name"] == self.bound and b["passed"] for b in run.get("bounds", ()))

    def _pass_rate(self, runs: Sequence[dict]) -> dict:
        n, k = len(runs), sum(self._passed(r) for r in runs)
        low, high = wilson_interval(k, n, self.confidence)
        return {"name": self.name, "kind": "pass_rate", "of": self.bound or "verdict", "scenario": self.scenario,
                "n": n, "passed_runs": k, "value": k / n if n else None, "ci": [low, high],
                "confidence": self.confidence, "limit": self.pass_rate_min, "judged_on": "wilson_lower",
                "passed": n > 0 and low >= self.pass_rate_min}

    def _statistic(self, runs: Sequence[dict]) -> dict:
        worst = math.inf if self.side == "max" else -math.inf
        values = []
        for r in runs:
            value = r.get("metrics", {}).get(self.metric)
            values.append(worst if value is None or not math.isfinite(value) else float(value))
        value = STATISTICS[self.statistic](values)
        ok = bool(values) and (value <= self.limit if self.side == "max" else value >= self.limit)
        return {"name": self.name, "kind": "statistic", "metric": self.metric, "statistic": self.statistic,
                "scenario": self.scenario, "n": len(values), "value": value if math.isfinite(value) else None,
                "limit": self.limit, "comparator": "le" if self.side == "max" else "ge", "confidence": None,
                "passed": ok}
