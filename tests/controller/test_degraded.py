"""Degraded controllers as a user swaps them in: a --config file for the shipped controller, run by the
bench through [run].controller; and the shipped controller knows only what the paper's knew."""
from __future__ import annotations

import ast
import os
import re
import sys
from pathlib import Path

import pytest

from bench import api
from bench.controller.config import default_config, load_config
from bench.controller.core import Controller
from bench.controller.gains import AXES, axis_models, closed_loop, step_overshoot
from support.paths import DATA as TEST_DATA

DATA = TEST_DATA / "controllers"
NO_ACCEL, HALF_DAMPING = DATA / "no_accel_feedback.toml", DATA / "half_depth_damping.toml"
SOFT_PITCH = DATA / "soft_pitch.toml"


def test_no_acceleration_feedback_keeps_the_gains_and_drops_the_inner_loop():
    base, degraded = default_config(), load_config(NO_ACCEL)
    assert degraded.gains() == base.gains()                        # K_p, K_v, K_m, k as designed
    laws = Controller(degraded).laws
    assert all(not degraded.axes[a].acceleration_feedback and not laws[a].acceleration_feedback for a in AXES)
    assert all(law.acceleration_feedback for law in Controller(base).laws.values())


def test_half_depth_damping_halves_the_depth_damping_gain_only():
    base, degraded = default_config().gains(), load_config(HALF_DAMPING).gains()
    assert degraded["depth"].K_v == pytest.approx(0.5 * base["depth"].K_v)
    assert (degraded["depth"].K_p, degraded["depth"].K_m, degraded["depth"].k) == (
        base["depth"].K_p, base["depth"].K_m, base["depth"].k)
    assert all(degraded[a] == base[a] for a in AXES if a != "depth")
    model = axis_models(default_config().plant)["depth"]
    _, zeta = closed_loop(degraded["depth"], model)
    assert zeta == pytest.approx(0.28, abs=0.01) and step_overshoot(zeta) == pytest.approx(0.39, abs=0.01)


def test_the_shipped_controller_has_no_cable_model_and_no_disturbance_feedforward():
    """Yaw's K is 0 whatever the tether (the paper's controller has no cable model); no bias on any
    axis (no buoyancy or tether feedforward) by default; the controller never reads tether_bias."""
    config = default_config()
    assert config.buoyancy_feedforward is False
    assert all(law.bias == 0.0 for law in Controller(config).laws.values())
    assert config.gains()["yaw"].k == 0.0
    other_tether = load_config(overrides=["model.tether_k=0.5", "model.tether_bias=2.0"])
    assert other_tether.gains() == config.gains()
    package = Path(sys.modules["bench.controller"].__file__).parent
    names = {node.value for path in package.glob("*.py") for node in ast.walk(ast.parse(path.read_text()))
             if isinstance(node, ast.Constant) and isinstance(node.value, str)}
    assert not {"tether_k", "tether_bias", "tether_psi0"} & names


def run_depth_step(tmp_path: Path, config: Path, monkeypatch):
    """The 0.5 m depth step of profiles/depth_steps (at 20 s) with the shipped controller and ``config``,
    as a user writes it in [run].controller."""
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    scenario = api.load("profiles/depth_steps", {"scenario.duration_s": 35.0, "bounds": [],
                                                 "run.controller": f"udrobot-controller --config {config}"})
    result = api.run(scenario, out=tmp_path / config.stem, report=False)
    assert result.summary["error"] is None, result.summary["error"]
    log = (result.out_dir / "controller.log").read_text()
    designs = ast.literal_eval(re.search(r"designs (\{.*\})", log).group(1))
    step, = result.summary["metrics"]["depth_steps"]
    return designs, step


def test_the_bench_runs_the_degraded_controllers_as_configured(tmp_path, monkeypatch):
    designs, step = run_depth_step(tmp_path, HALF_DAMPING, monkeypatch)
    assert designs["depth"]["damping_scale"] == 0.5
    assert step["overshoot_pct"] > 20.0      # linear theory 39 %, the quadratic drag takes some; shipped 14.5 %
    designs, step = run_depth_step(tmp_path, NO_ACCEL, monkeypatch)
    assert not any(designs[a]["acceleration_feedback"] for a in AXES)
    assert step["overshoot_pct"] < 8.0       # zeta 0.65 without K_m: 6.6 % in linear theory; shipped 14.5 %


@pytest.mark.timeout(1500)
def test_the_pool_ball_bounds_have_teeth_against_a_degraded_controller(tmp_path, monkeypatch):
    """The ball in the shipped pool at its own seed: the shipped controller meets every bound, the one
    with its depth damping halved fails the overshoot bound (30 %) and tracks depth worse (at this seed
    still under the RMS bound, 1.3 x the paper's 0.0432 m).  Over seeds (docs/calibration.md): the shipped
    passes 16 of 20, the degraded none of 5, by its overshoot."""
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    shipped = api.run(api.load("ball"), out=tmp_path / "shipped", report=False)
    degraded = api.run(api.load("ball", {"run.controller": f"udrobot-controller --config {HALF_DAMPING}"}),
                       out=tmp_path / "degraded", report=False)
    assert shipped.summary["error"] is None and degraded.summary["error"] is None
    assert shipped.verdict == "pass", [b["name"] for b in shipped.bounds if not b["passed"]]
    failed = {b["name"] for b in degraded.bounds if not b["passed"]}
    overshoot = "depth overshoot on reference changes"
    assert overshoot in failed
    assert degraded.bound("depth RMS error")["value"] > shipped.bound("depth RMS error")["value"]
    assert degraded.bound(overshoot)["value"] > 2 * shipped.bound(overshoot)["value"]     # 33 % against 12 %


def test_soft_pitch_halves_the_pitch_loops_stiffness_through_algorithm_1():
    """omega_b over sqrt 2: omega_n^2 halves, so the loop's stiffness K_p + k does (k, the restoring moment,
    is the robot's); the other axes as shipped."""
    shipped, soft = default_config(), load_config(SOFT_PITCH)
    base, degraded = shipped.gains(), soft.gains()
    ratio = (soft.axes["pitch"].omega_b / shipped.axes["pitch"].omega_b) ** 2
    assert ratio == pytest.approx(0.5, rel=2e-3)                   # 2.83 / 4.0 rad/s
    b, d = base["pitch"], degraded["pitch"]
    assert d.K_p + d.k == pytest.approx(ratio * (b.K_p + b.k), rel=1e-9)
    assert d.k == b.k and d.K_p < 0.3 * b.K_p                      # 0.72 against 2.62 N m/rad
    assert all(degraded[a] == base[a] for a in AXES if a != "pitch")


def test_the_pool_bottle_pitch_bound_has_teeth_against_a_soft_pitch_loop(tmp_path, monkeypatch):
    """The bottle test's trim (its centre of mass 3.3 mm forward) is a steady pitch moment from the first
    second: over the first 90 s of the pool's bottle at its own seed the shipped controller's sensed pitch
    RMS is under the bound (1.3 x the paper's 0.0527 rad), the soft pitch loop's over it (about twice the
    shipped one's).  Over seeds 1-4 of the whole test (docs/calibration.md): 0.106-0.108 rad, 0 of 4 pass."""
    monkeypatch.setenv("PATH", f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    first = {"scenario.duration_s": 90.0}
    shipped = api.run(api.load("bottle", first), out=tmp_path / "shipped", report=False)
    soft = api.run(api.load("bottle", {**first, "run.controller": f"udrobot-controller --config {SOFT_PITCH}"}),
                   out=tmp_path / "soft", report=False)
    assert shipped.summary["error"] is None and soft.summary["error"] is None
    pitch = "pitch RMS error"
    assert shipped.bound(pitch)["passed"] and not soft.bound(pitch)["passed"]
    assert soft.bound(pitch)["value"] > 1.6 * shipped.bound(pitch)["value"]
