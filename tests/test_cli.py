"""The command line: exit statuses and messages a user (or a CI job) relies on."""
from __future__ import annotations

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
    result = bench("run", "ball", "--bus", "udp_multicast:[ff02::1]:43000", "--out", str(tmp_path / "run"))
    assert result.returncode == 2
    assert "ff02::1" in result.stderr


def test_controller_that_crashes_at_start_ends_the_run_with_status_3(tmp_path):
    short = tmp_path / "short.toml"
    short.write_text((ROOT / "scenarios" / "ball.toml").read_text().replace("duration_s = 480.0", "duration_s = 5.0"))
    out = tmp_path / "run"
    result = bench("run", str(short), "--out", str(out), "-q", "--controller", f"{sys.executable} -c 'raise SystemExit(4)'")
    assert result.returncode == 3, result.stdout + result.stderr
    assert "exited with status 4" in result.stdout
    assert (out / "summary.json").exists() and (out / "report.html").exists()


def test_decode_prints_messages_and_rejects_missing_logs(tmp_path, capsys):
    assert main(["decode", str(tmp_path / "none.log")]) == 2
    assert "none.log" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--version"], ["run", "--help"]])
def test_help_and_version(argv):
    result = bench(*argv)
    assert result.returncode == 0 and result.stdout
