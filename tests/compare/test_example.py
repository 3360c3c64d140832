"""The shipped example log (examples/ball-pool): it reads, it is what its truth.toml says it is (a short
regeneration gives its first frames byte for byte), and it fails the roll bound the shipped plant passes."""
from __future__ import annotations

import can
import pytest
from support.paths import ROOT

from bench import api
from bench.compare import example
from bench.recorded import read_log
from bench.recorded.judge import summary_of
from bench.scenario.setfile import load_set_file


def frames(path, until_s):
    out = []
    with can.LogReader(path) as reader:
        for m in reader:
            if m.timestamp >= until_s:
                break
            out.append((round(m.timestamp, 6), m.arbitration_id, m.is_fd, bytes(m.data)))
    return out


def test_the_example_is_the_ball_with_the_truths_keys_changed():
    keys = {"pool.mass.com_y_m", "pool.mass.buoyancy_N", "plant.tether_bias"}
    assert set(load_set_file(example.TRUTH)) == keys
    s, shipped = api.load(example.SCENARIO, set_file=example.TRUTH), api.load(example.SCENARIO)
    mass, shipped_mass = dict(s.pool.models)["mass"], dict(shipped.pool.models)["mass"]
    assert mass.com_y_m != shipped_mass.com_y_m and mass.buoyancy_N != shipped_mass.buoyancy_N
    assert s.plant["tether_bias"] != shipped.plant["tether_bias"]
    readme = (ROOT / "docs" / "replay.md").read_text()
    for key in keys:                                        # the walk-through states the truth
        section, name = key.rsplit(".", 1)
        value = s.plant[name] if section == "plant" else getattr(mass, name)
        assert f"{name} = {value:g}" in readme, key


@pytest.mark.e2e
def test_a_short_regeneration_gives_the_shipped_logs_first_frames(tmp_path, fmu_path):
    made = example.make(tmp_path, duration_s=12.0, fmu=fmu_path)
    regenerated, shipped = frames(made, 11.5), frames(example.LOG, 11.5)
    assert len(regenerated) > 1000
    assert regenerated == shipped


def test_the_example_fails_the_roll_bound_alone():
    run = read_log(example.LOG, carry_depths=4)
    assert [s.stage for s in run.stages] == [1, 2, 3, 4] and run.duration_s > 450
    summary = summary_of(run, api.load(example.SCENARIO))
    rms = {b["name"]: b["passed"] for b in summary["bounds"] if b["metric"].startswith("rmse_")}
    assert rms == {"depth RMS error": True, "pitch RMS error": True, "roll RMS error": False,
                   "yaw RMS error": True}
    assert summary["verdict"] == "fail"
