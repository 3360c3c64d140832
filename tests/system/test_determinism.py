"""Same scenario and seed, same recorded data; another seed, other noise (rule 6)."""
from __future__ import annotations

from pathlib import Path

import pytest

from bench.cosim.runner import RunOptions, run_scenario
from bench.scenario import scenarios_dir
from bench.scenario.loader import load


@pytest.fixture(scope="module")
def short_ball(tmp_path_factory) -> Path:
    text = (scenarios_dir() / "ball.toml").read_text().replace("duration_s = 624.0", "duration_s = 25.0")
    path = tmp_path_factory.mktemp("scenario") / "ball25.toml"
    path.write_text(text)
    return path


def run(path: Path, out: Path, seed: int | None = None) -> bytes:
    run_scenario(load(path), RunOptions(out_dir=out, seed=seed, progress=False, report=False))
    return (out / "telemetry.csv").read_bytes()


def test_same_seed_gives_identical_telemetry_and_bus_log(short_ball, tmp_path):
    first = run(short_ball, tmp_path / "a")
    second = run(short_ball, tmp_path / "b")
    assert len(first.splitlines()) == 2501            # header + 25 s / 10 ms
    assert first == second
    assert (tmp_path / "a" / "bus.log").read_bytes() == (tmp_path / "b" / "bus.log").read_bytes()


def test_another_seed_gives_other_noise(short_ball, tmp_path):
    assert run(short_ball, tmp_path / "a", seed=1) != run(short_ball, tmp_path / "b", seed=2)
