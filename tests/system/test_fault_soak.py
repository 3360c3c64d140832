"""The soak benchmark on a short run: it samples the bench and its controller and prints the figures
(the hour-long run itself is ``bench benchmark soak``, never a test)."""

import pytest

from bench.benchmarks import BENCHMARKS, DEFAULT
from bench.benchmarks import soak
from support.paths import ROOT


def test_soak_is_registered_but_not_in_the_default_set():
    assert "soak" in BENCHMARKS and "soak" not in DEFAULT and DEFAULT == ("table",)     # bench benchmark: the table


@pytest.mark.skipif(soak.rss_mb() is None, reason="reads /proc (Linux)")
def test_a_short_soak_reports_memory_and_descriptors_of_bench_and_controller(capsys):
    # A sample is kept only between two growths of telemetry.csv, which grows a block at a time: 12 s
    # gave 1-3 samples at 0.05 s looks on a quiet machine (the run took 0.9 s), one too few at times;
    # 30 s at 0.01 s gives 6-9 there, and more looks on a loaded machine, where the run is slower.
    f = soak.run(sim_seconds=30.0, sample_s=0.01)
    out = capsys.readouterr().out
    assert f["sim_time_s"] == 30.0 and f["samples"] >= 2
    assert all(v is not None and v > 10 for v in (*f["bench_rss_mb"], *f["controller_rss_mb"]))
    assert f["bench_fds"][1] == f["bench_fds"][0] and f["controller_fds"][1] == f["controller_fds"][0]  # no growth
    assert f["bench_before_after"]["fds"][0] == f["bench_before_after"]["fds"][1]    # all closed again
    assert abs(f["bench_growth_mb"]) < soak.TARGET_GROWTH_MB
    assert "soak ball: 30 s simulated" in out and out.count("RSS") == 3
    assert "verdict:" not in out                                                    # the bounds table is kept out


def test_the_sampler_keeps_a_sample_when_the_file_grows_seconds_later(tmp_path):
    """On a loaded machine telemetry.csv grows a block at a time, many looks apart: a sample taken
    after one growth is kept at the next, however many looks in between saw no growth."""
    progress = tmp_path / "telemetry.csv"
    sampler = soak.Sampler(progress, period_s=1.0)
    with open(progress, "wb", buffering=0) as recorder:          # held open, as the recorder does
        for size in (10, 20, 20, 20, 20, 30, 30, 30, 40):      # looks: start, then growth every few looks
            recorder.write(b"x" * (size - progress.stat().st_size))
            sampler.sample()
    assert len(sampler.bench) == 2                               # taken at 20 and 30, kept at 30 and 40


def test_the_sampler_counts_nothing_once_the_recorder_closed_the_file(tmp_path):
    """A look that races the end of the run (the file grew by its last rows, then was closed)
    takes no sample: the descriptors of the run being written up are not the loop's."""
    progress = tmp_path / "telemetry.csv"
    sampler = soak.Sampler(progress, period_s=1.0)
    with open(progress, "wb", buffering=0) as recorder:
        for size in (10, 20, 30):
            recorder.write(b"x" * 10)
            sampler.sample()
    for size in (40, 50, 60):                                    # grows, but nobody holds it open
        progress.write_bytes(b"x" * size)
        sampler.sample()
    assert len(sampler.bench) == 2                               # taken at 20 and 30 (open), none after


@pytest.mark.skipif(soak.rss_mb() is None, reason="reads /proc (Linux)")
def test_a_descriptor_kept_open_is_counted_in_every_look(tmp_path):
    before = soak.steady_fds()
    with open(tmp_path / "kept", "w"):
        assert soak.steady_fds() == before + 1
    assert soak.steady_fds() == before


def test_the_pool_cost_benchmark_runs_the_same_scenario_with_and_without_the_pool(tmp_path, capsys):
    from bench.benchmarks import run
    short = tmp_path / "ball_short.toml"
    short.write_text((ROOT / "scenarios" / "ball.toml").read_text()
                     .replace("duration_s = 624.0", "duration_s = 6.0"))
    f = run.pool_cost(str(short), pairs=2)
    out = capsys.readouterr().out
    assert f["pool_step_us"] > 0 and f["ideal_step_us"] > 0
    assert f["ideal_cpu_us"] > 0 and f["pool_cpu_us"] > 0          # the runs' counters.loop_cpu_s, per step
    assert len(f["pool_cpu_deltas_us"]) == 2
    assert f"pool {short}: 2 pairs, the least of each: a step costs" in out and "target < 10 %" in out
