"""The edges of the command line a user meets first: unknown benchmark names, a closed pipe, a bad
--set, a mistyped scenario name, a procedure cut short by its duration."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from bench.benchmarks import BENCHMARKS
from bench.cli import main


def test_an_unknown_benchmark_is_bad_input_naming_every_benchmark(capsys):
    assert main(["benchmark", "nope"]) == 2
    err = capsys.readouterr().err
    assert "benchmark 'nope'" in err and all(name in err for name in BENCHMARKS)


def test_benchmark_help_lists_the_benchmarks(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["benchmark", "--help"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0 and all(name in out for name in BENCHMARKS)


def test_a_closed_pipe_ends_the_listing_quietly():
    """``bench list --keys | head -1``: the reader leaves after one line; no traceback, status 0."""
    reader = subprocess.Popen(["head", "-c", "10"], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL)
    bench = subprocess.run([sys.executable, "-m", "bench.cli", "list", "--keys"], stdout=reader.stdin,
                           stderr=subprocess.PIPE, text=True, timeout=60)
    reader.stdin.close()
    reader.wait(timeout=10)
    assert bench.returncode == 0 and "Traceback" not in bench.stderr and "BrokenPipe" not in bench.stderr


@pytest.mark.parametrize("assignment, key, expected", [
    ("scenario.duration_s=abc", "[scenario].duration_s", "expected a number"),
    ("nope.x=1", "[nope]", "one of the sections"),
    ("pilot.max_tries=0", "[pilot].max_tries", "expected an integer >= 1"),
])
def test_a_bad_set_is_blamed_on_the_option_and_names_the_file(capsys, assignment, key, expected):
    assert main(["run", "ball", "--set", assignment, "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"bench: error: --set {assignment} (on ") and "ball.toml): " in err
    assert key in err and expected in err


def test_a_scenario_name_close_to_a_shipped_one_is_suggested(capsys):
    assert main(["run", "balll", "-q"]) == 2
    err = capsys.readouterr().err
    assert "balll" in err and "did you mean ball?" in err
    assert main(["run", "xyzzy", "-q"]) == 2
    assert "did you mean" not in capsys.readouterr().err


def test_a_ball_cut_short_by_its_duration_says_so_and_why_bounds_are_not_judged(tmp_path, capsys):
    out = tmp_path / "short"
    assert main(["run", "ball", "--set", "scenario.duration_s=3", "--out", str(out), "-q", "--no-report"]) == 1
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cut_short"] == ("the run ended in stage 1 (duration_s = 3 s), before stage 4, "
                                    "the procedure's last")
    assert f"cut short: {summary['cut_short']}" in printed
    undefined = [b for b in summary["bounds"] if b["value"] is None]
    assert {b["name"] for b in undefined} >= {"grasp within the allowed tries", "released elsewhere"}
    assert all(b["note"] == "not judged: the run ended in stage 1 (duration_s = 3 s)" and b["passed"] is False
               for b in undefined)
    assert all("note" not in b for b in summary["bounds"] if b["value"] is not None)
    assert "not judged" in printed
    assert (out / "junit.xml").is_file() and "not judged: the run ended in stage 1" in (out / "junit.xml").read_text()
    assert not (out / "report.html").exists() and not list(out.glob("*.png"))     # --no-report
