"""Bad options of ``bench run`` exit 2 naming the option, a run directory holds
one run (item 7), and the run says which controller command it executes (item 9)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bench.cli import main
from bench.cosim.process import die_with_parent
from support.processes import quiet_scenario


def run_cli(capsys, *argv) -> tuple[int, str]:
    status = main(["run", *argv])
    captured = capsys.readouterr()
    return status, captured.out + captured.err


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    return quiet_scenario(tmp_path_factory.mktemp("scenario"), 1.0, timeout_s=5.0)


BAD_OPTIONS = {
    "negative seed": (["--seed", "-1"], "--seed: expected an integer >= 0, got -1"),
    "unclosed quote": (["--controller", "python 'x"], "--controller: expected a command line"),
    "empty controller": (["--controller", ""], "--controller: expected a command line"),
    "empty bus": (["--bus", ""], "--bus: bus spec: expected text such as"),
    "fd=maybe": (["--bus", "udp_multicast:[ff11::1]:43000,fd=maybe"], "fd='maybe', expected true or false"),
    "fresh fd=maybe": (["--bus", "udp_multicast,fd=maybe"], "takes only fd=true/false"),
    "hop_limit=0.0": (["--bus", "udp_multicast:[ff11::1]:43000,hop_limit=0.0"], "hop_limit=0.0, expected an integer"),
    "missing interface": (["--bus", "socketcan:nosuchcan0"], "--bus socketcan:nosuchcan0: cannot open the bus"),
}


@pytest.mark.parametrize("case", BAD_OPTIONS, ids=list(BAD_OPTIONS))
def test_a_bad_option_exits_2_naming_it_and_leaves_no_run(capsys, tmp_path, scenario, case):
    argv, expected = BAD_OPTIONS[case]
    out = tmp_path / "run"
    status, text = run_cli(capsys, str(scenario), "-q", "--out", str(out), *argv)
    assert status == 2, text
    assert expected in text and "internal error" not in text and "Traceback" not in text
    assert not out.exists()                   # refused before the run started


def test_out_on_a_file_or_a_missing_parent_exits_2(capsys, tmp_path, scenario):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    status, text = run_cli(capsys, str(scenario), "-q", "--out", str(a_file))
    assert status == 2 and f"--out {a_file}: expected a folder, it is a file" in text
    status, text = run_cli(capsys, str(scenario), "-q", "--out", str(tmp_path / "missing" / "run"))
    assert status == 2 and f"its parent folder {tmp_path / 'missing'} does not exist" in text
    assert not (tmp_path / "missing").exists()


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a read-only tmpfs needs root")
def test_out_on_a_read_only_file_system_exits_2(capsys, tmp_path, scenario):
    mnt = tmp_path / "ro"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m,ro", "tmpfs", str(mnt)]).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        status, text = run_cli(capsys, str(scenario), "-q", "--out", str(mnt / "run"))
    finally:
        subprocess.run(["umount", str(mnt)], check=True)
    assert status == 2 and f"--out {mnt / 'run'}: cannot write there (Read-only file system)" in text


def bench(*argv) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench.cli", "run", *argv], capture_output=True, text=True,
                          timeout=180, preexec_fn=die_with_parent())


def test_a_non_empty_out_is_refused_unless_overwrite_which_clears_it(tmp_path, scenario):
    out = tmp_path / "run"
    first = bench(str(scenario), "-q", "--out", str(out))
    assert first.returncode == 0, first.stderr
    (out / "bench-error.txt").write_text("left by an earlier run")
    log_size = (out / "controller.log").stat().st_size
    again = bench(str(scenario), "-q", "--out", str(out))
    assert again.returncode == 2 and f"--out {out}: the folder is not empty" in again.stderr
    assert "--overwrite" in again.stderr and (out / "bench-error.txt").exists()
    third = bench(str(scenario), "-q", "--out", str(out), "--overwrite")
    assert third.returncode == 0, third.stderr
    assert not (out / "bench-error.txt").exists()                      # every file is of this run
    assert (out / "controller.log").stat().st_size <= 1.5 * log_size   # not appended to the first run's
    assert json.loads((out / "summary.json").read_text())["verdict"] == "pass"


def test_the_run_prints_the_controller_command_it_executes(tmp_path, scenario):
    run = bench(str(scenario), "-q", "--out", str(tmp_path / "run"),
                "--controller", f"{sys.executable} -m bench.controller")
    assert run.returncode == 0, run.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert f"controller: {sys.executable} -m bench.controller --bus {summary['bus']}" in run.stdout


def test_summary_json_is_reserved_before_the_run_and_completed_after(tmp_path, scenario):
    from bench.cosim.verdict import SUMMARY_RESERVED_BYTES, reserve_summary
    from bench.scenario.loader import load

    reserve_summary(load(scenario), tmp_path, "udp_multicast:[ff11::1]:1")
    reserved = (tmp_path / "summary.json").read_text()
    assert len(reserved) == SUMMARY_RESERVED_BYTES
    assert json.loads(reserved)["verdict"] == "error" and "did not finish" in json.loads(reserved)["error"]


def test_the_shipped_dropout_scenarios_say_the_verdict_their_tests_assert():
    from bench.scenario import scenarios_dir

    for name in ("sensor_dropout", "sensor_dropout_depth"):
        text = (scenarios_dir() / "faults" / f"{name}.toml").read_text()
        assert "expected verdict: fail" not in text and "expected verdict: pass" in text
        assert 'expect = "pass"' in text                  # what bench run and the pytest plugin honour
