"""The figures of ``bench benchmark``: the start-up split adds up, the loop share, the one table (no timing asserts)."""
from __future__ import annotations

import pytest

from bench.benchmarks import pingpong, startup, table
from bench.sweep.runner import loop_share

COUNTERS = {"startup_wall_s": {"fmu_loaded": 0.1, "controller_ready": 0.5, "first_step": 0.01},
            "loop_wall_s": 0.05, "teardown_wall_s": 0.08}


def test_the_start_up_split_adds_up_to_the_whole_command():
    parts = startup.split(1.0, COUNTERS, bare=0.02, imports=0.3, scenario=0.03)
    assert parts["FMU"] == 0.1 and parts["controller ready"] == pytest.approx(0.4)    # the wait beyond the FMU
    assert parts["loop (the other steps)"] == pytest.approx(0.04) and parts["first step"] == 0.01
    assert sum(parts.values()) == pytest.approx(1.0) and parts["other"] == pytest.approx(0.02)


def test_a_split_of_counters_from_an_older_run_is_still_whole():
    parts = startup.split(2.0, {"loop_wall_s": 1.0}, bare=0.0, imports=0.5, scenario=0.0)
    assert parts["FMU"] == 0.0 and parts["controller ready"] == 0.0 and sum(parts.values()) == pytest.approx(2.0)


def test_loop_share_of_the_workers_wall_time():
    runs = [{"loop_wall_s": 3.0}, {"loop_wall_s": 1.0}, {"loop_wall_s": 2.0}]
    assert loop_share(runs, workers=2, wall_s=5.0) == pytest.approx(6.0 / 10.0)
    assert loop_share(runs[:1], workers=4, wall_s=5.0) == pytest.approx(3.0 / 5.0)   # one run keeps one worker busy
    assert loop_share(runs + [{"loop_wall_s": None}], workers=2, wall_s=5.0) is None  # a run that never looped
    assert loop_share([], workers=2, wall_s=5.0) is None


def test_one_table_with_every_figure_and_its_target():
    start = {"whole command, --no-report": 0.9, "its CPU time (both processes)": 1.2, "interpreter and imports": 0.4,
             "scenario": 0.02, "FMU": 0.05, "controller ready": 0.2, "first step": 0.004, "teardown": 0.1,
             "controller ready after its start": 0.45, "whole command, with the report": 1.8, "report": 0.7}
    steps = {"step_us": 210.0, "floor_us": 120.0, "ratio": 1.75, "cpu_us": 150.0, "floor_cpu_us": 60.0,
             "cpu_ratio": 2.5}
    text = table.format_table(table.rows(start, steps, {"share": 0.71, "workers": 2, "wall_s": 9.5},
                                         {"parallel": 4, "one": 5.0, "many": 7.5, "ratio": 1.5}), load=0.3)
    lines = text.splitlines()
    assert lines[0] == "| figure | value | against |" and text.count("target") == 4
    assert "| 1.75x |" in text and "| 71 % |" in text and "| 1.50x |" in text and "| 0.90 s |" in text
    assert lines[-1].endswith("load average 0.3 at the end")


def test_the_ping_pong_floor_runs_two_processes_that_import_nothing_of_the_bench():
    source = open(pingpong.__file__).read()
    assert "import bench" not in source and "from bench" not in source and "from ." not in source
    seconds, cpu_s = pingpong.measure(steps=50)
    assert seconds > 0.0 and cpu_s > 0.0           # 50 lockstep steps, each answered (else it raises)
