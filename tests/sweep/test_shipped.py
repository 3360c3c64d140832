"""The shipped sweep files (sweeps/): each expands into runs the scenario loader accepts, with
requirements that name bounds of its scenarios, and a limit a sweep puts on a procedure's RMS
metric is that procedure's own bound (one source of truth, kept in step by this test)."""
from __future__ import annotations


import pytest

from bench.scenario.loader import load as load_scenario
from bench.sweep.plan import expand
from bench.sweep.spec import load
from support.paths import ROOT

SWEEPS = sorted((ROOT / "sweeps").glob("*.toml"))
NOT_SWEEPS = {"descent.toml"}           # a scenario that smoke.toml sweeps, not a sweep


@pytest.mark.parametrize("path", [p for p in SWEEPS if p.name not in NOT_SWEEPS], ids=lambda p: p.stem)
def test_a_shipped_sweep_expands_into_distinct_valid_runs(path):
    plans = expand(load(path))          # ScenarioError on any run the loader refuses, or a requirement of no bound
    assert plans
    assert len({p.hash for p in plans}) == len(plans), "two runs of the sweep are the same run"


@pytest.mark.parametrize("path", [p for p in SWEEPS if p.name not in NOT_SWEEPS], ids=lambda p: p.stem)
def test_a_sweep_limit_on_an_rms_metric_is_the_procedure_s_bound(path):
    sweep = load(path)
    scenarios = {s.name: s for s in map(load_scenario, sweep.scenarios)}
    checked = 0
    for req in sweep.requirements:
        if req.metric is None or not req.metric.startswith("rmse_") or req.side != "max":
            continue
        for name in [req.scenario] if req.scenario else scenarios:
            bound = {b.metric: b for b in scenarios[name].bounds}[req.metric]
            assert req.limit == bound.max, f"{path.name}: {req.name} limits {req.metric} of {name} to " \
                                           f"{req.limit}, its bound is {bound.max}"
            checked += 1
    assert checked or path.stem not in ("procedures", "robustness")
