"""The command line: exit statuses and messages a user (or a CI job) relies on."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bench.cli import main

ROOT = Path(__file__).resolve().parent.parent


def bench(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def test_list_shows_the_three_procedures(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("ball", "bottle", "plant"):
        assert name in out


def test_malformed_scenario_exits_2_naming_file_key_expected(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text((ROOT / "scenarios" / "ball.toml").read_text().replace("mass_kg = 0.121", "mass_kg = -1"))
    result = bench("run", str(path), "--out", str(tmp_path / "run"))
    assert result.returncode == 2
    assert f"{path}: [object].mass_kg: expected a number > 0 (kg), got -1" in result.stderr
    assert not (tmp_path / "run").exists()          # nothing started


def test_missing_scenario_exits_2(tmp_path):
    result = bench("run", str(tmp_path / "nope.toml"))
    assert result.returncode == 2 and "nope.toml" in result.stderr


def test_bad_bus_spec_exits_2(tmp_path):
    # not ff11::/16: refused (a default bus keeps hop_limit=0)
    result = bench("run", "ball", "--bus", "udp_multicast:[ff02::1]:43000", "--out", str(tmp_path / "run"))
    assert result.returncode == 2
    assert "ff02::1" in result.stderr


def test_controller_that_crashes_at_start_ends_the_run_with_status_3(tmp_path):
    short = tmp_path / "short.toml"
    short.write_text((ROOT / "scenarios" / "ball.toml").read_text().replace("duration_s = 624.0", "duration_s = 5.0"))
    out = tmp_path / "run"
    result = bench("run", str(short), "--out", str(out), "-q",
                   "--controller", f"{sys.executable} -c 'raise SystemExit(4)'")
    assert result.returncode == 3, result.stdout + result.stderr
    assert "exited with status 4" in result.stdout
    assert (out / "summary.json").exists() and (out / "report.html").exists()


def test_a_controller_command_that_does_not_exist_exits_2_and_summary_json_says_why(tmp_path):
    out = tmp_path / "run"
    result = bench("run", "ball", "--out", str(out), "-q", "--controller", "no-such-controller --config x.toml")
    assert result.returncode == 2, result.stdout + result.stderr
    assert "cannot start the controller 'no-such-controller'" in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "error" and "cannot start the controller 'no-such-controller'" in summary["error"]


def test_decode_prints_messages_and_rejects_missing_logs(tmp_path, capsys):
    assert main(["decode", str(tmp_path / "none.log")]) == 2
    assert "none.log" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--version"], ["run", "--help"]])
def test_help_and_version(argv):
    result = bench(*argv)
    assert result.returncode == 0 and result.stdout


def short_scenario(tmp_path: Path, duration_s: float, run_extra: str = "") -> Path:
    text = (ROOT / "scenarios" / "ball.toml").read_text().replace("duration_s = 624.0", f"duration_s = {duration_s}")
    text = text.replace("lockstep_timeout_s = 5.0", "lockstep_timeout_s = 5.0\n" + run_extra)
    path = tmp_path / "short.toml"
    path.write_text(text)
    return path


def test_no_controller_on_the_bus_ends_with_status_3(tmp_path):
    path = short_scenario(tmp_path, 5.0, "startup_timeout_s = 1.0")
    result = bench("run", str(path), "--out", str(tmp_path / "run"), "-q", "--controller", "none")
    assert result.returncode == 3
    assert "no controller (node 10) on the bus within 1 s" in result.stdout


def test_realtime_mode_paces_by_the_wall_clock_and_reports_jitter(tmp_path):
    import json
    path = short_scenario(tmp_path, 3.0)
    result = bench("run", str(path), "--out", str(tmp_path / "run"), "-q", "--realtime")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["error"] is None, result.stdout + result.stderr
    rt = summary["realtime"]
    assert rt["steps"] == 300
    assert 0.0 <= rt["jitter_p50_s"] <= rt["jitter_p99_s"] <= rt["jitter_max_s"] < 1.0 and rt["missed_deadlines"] >= 0
    assert summary["wall_time_s"] >= 3.0                     # it really took the simulated time
    assert summary["counters"]["commands_received"] > 200     # the controller kept up without lockstep
    assert summary["counters"]["plant_steps_while_controller_answers"] == 0   # nothing is waited for


def test_report_regenerates_from_the_files(tmp_path):
    path = short_scenario(tmp_path, 5.0)
    out = tmp_path / "run"
    bench("run", str(path), "--out", str(out), "-q")
    (out / "report.html").unlink()
    (out / "junit.xml").unlink()
    result = bench("report", str(out))
    assert result.returncode == 0, result.stderr
    assert (out / "report.html").stat().st_size > 0 and (out / "junit.xml").stat().st_size > 0


def test_report_of_a_missing_directory_exits_2(tmp_path):
    result = bench("report", str(tmp_path / "none"))
    assert result.returncode == 2 and "none" in result.stderr
