"""bench.api.run: quiet by default, a result to read, expect honoured by bench run."""
from __future__ import annotations

import json

import pytest

from bench import api
from bench.cli import main

SHORT = {"scenario.duration_s": 12.0}          # esc_dead: thruster 1 stops at 10 s, grasped at ~7 s


@pytest.fixture(scope="module")
def esc_dead(tmp_path_factory, fmu_path):
    out = tmp_path_factory.mktemp("api-run")
    return api.run(api.load("faults/esc_dead", SHORT), out=out, report=False, fmu=fmu_path)


def test_run_is_quiet_and_returns_the_verdict(esc_dead, capsys):
    assert capsys.readouterr() == ("", "")
    assert esc_dead.verdict == "fail" and esc_dead.expect == "fail" and esc_dead.as_expected
    assert esc_dead.exit_status == 1 and esc_dead.expected_status == 0
    roll = esc_dead.bound("roll RMS error")
    assert roll["passed"] is False and roll["value"] > roll["limit"]
    with pytest.raises(KeyError, match="no such bound"):
        esc_dead.bound("nope")


def test_the_result_is_the_summary_on_disk(esc_dead):
    on_disk = json.loads((esc_dead.out_dir / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(esc_dead.summary))
    assert on_disk["expect"] == "fail"
    assert esc_dead.files["telemetry.csv"].is_file()


def test_bench_run_exits_0_for_the_expected_failure_and_names_no_missing_report(tmp_path, fmu_path, capsys):
    status = main(["run", "faults/esc_dead", "--set", "scenario.duration_s=12", "--out", str(tmp_path),
                   "--fmu", str(fmu_path), "-q"])
    out = capsys.readouterr().out
    assert status == 0
    assert "verdict: FAIL (expected fail)" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(12.0)
    # written at start for can.viewer
    assert (tmp_path / "bus.txt").read_text().splitlines()[0] == summary["bus"]
    assert {"bus.txt", "depth.png", "report.html", "junit.xml", "bus.log"} <= set(summary["files"])
    assert all((tmp_path / rel).is_file() for rel in summary["files"].values())
