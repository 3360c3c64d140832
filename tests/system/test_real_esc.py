"""Real-ESC mode end to end: ``bench run --real-esc`` against the ESC stand-in (bench/hil/esc_standin.py),
a separate process with its own python-can bus, wall clock and dronecan framing, on the real bus path."""
from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from support.processes import quiet_scenario

from bench.canbus.bus import BusSpec
from bench.cosim.process import die_with_parent
from bench.telemetry.table import Telemetry

STANDIN_K = 300.0            # the stand-in's temperature; the emulated ESCs report 293.15 K (bench/udrobot.toml)


def scenario(tmp_path: Path, duration_s: float, **run: float) -> Path:
    path = quiet_scenario(tmp_path, duration_s)
    extra = "".join(f"{key} = {value}\n" for key, value in run.items())
    path.write_text(path.read_text().replace("[run]\n", f"[run]\n{extra}", 1))
    return path


@pytest.fixture
def standin():
    started: list[subprocess.Popen] = []

    def start(spec: BusSpec, *args: str) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, "-m", "bench.hil.esc_standin", "--bus", str(spec),
                                 "--rpm-full-scale", "3000", *args], preexec_fn=die_with_parent())
        started.append(proc)
        return proc
    yield start
    for proc in started:
        if proc.poll() is None:
            proc.terminate()
        proc.wait(10)


def bench(path: Path, out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(path), "--out", str(out), "-q", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent())


def finish(proc: subprocess.Popen, out: Path, timeout_s: float = 180.0) -> tuple[int, dict, str]:
    stdout, stderr = proc.communicate(timeout=timeout_s)
    return proc.returncode, json.loads((out / "summary.json").read_text()), stdout + stderr


def test_the_plant_follows_the_rotor_speeds_the_real_escs_report(tmp_path, standin):
    spec = BusSpec.fresh_default()
    standin(spec)
    out = tmp_path / "run"
    code, summary, text = finish(bench(scenario(tmp_path, 4.0), out, "--bus", str(spec), "--real-esc"), out)
    assert summary["error"] is None and code in (0, 1), text
    assert "own_id_conflict" not in summary["counters"]["receive_errors"]      # the bench claims no ESC id
    tel = Telemetry.load(out / "telemetry.csv")
    heard = tel["esc1_temperature_K"] == STANDIN_K
    assert heard.mean() > 0.9                                              # every ESC column from the stand-in
    for i in range(1, 5):
        np.testing.assert_array_equal(tel[f"esc{i}_temperature_K"][heard], STANDIN_K)
        rpm = tel[f"rpm{i}"]
        assert 50 < np.abs(rpm).max() <= 3000 and np.all(rpm == np.round(rpm))   # as esc.Status reports them (int)
        thrust = tel[f"thrust{i}_N"]
        assert (np.all(thrust[rpm == 0] == 0)
                and np.all(np.sign(thrust[np.abs(rpm) > 200]) == np.sign(rpm[np.abs(rpm) > 200])))
    assert summary["realtime"]["steps"] == 400 and "jitter_p99_s" in summary["realtime"]
    assert [b for b in summary["bounds"] if b["name"] == "esc_health"][0]["passed"]


def test_one_real_esc_over_classic_frames_and_three_emulated(tmp_path, standin):
    spec = BusSpec.fresh_default(fd=False)
    assert "fd=false" in str(spec)
    standin(spec, "--thrusters", "2")
    out = tmp_path / "run"
    code, summary, text = finish(bench(scenario(tmp_path, 3.0), out, "--bus", str(spec), "--real-esc", "2"), out)
    assert summary["error"] is None and code in (0, 1), text
    tel = Telemetry.load(out / "telemetry.csv")
    assert (tel["esc2_temperature_K"] == STANDIN_K).mean() > 0.9 and np.abs(tel["rpm2"]).max() > 50
    assert np.all(tel["rpm2"] == np.round(tel["rpm2"]))
    for i in (1, 3, 4):                                                    # the bench's own T200 model
        np.testing.assert_array_equal(tel[f"esc{i}_temperature_K"], 293.15)
        assert np.abs(tel[f"rpm{i}"]).max() > 50 and np.any(tel[f"rpm{i}"] != np.round(tel[f"rpm{i}"]))


def test_an_esc_that_goes_silent_ends_the_run_with_exit_3_and_an_event(tmp_path, standin):
    spec = BusSpec.fresh_default()
    esc = standin(spec)
    out = tmp_path / "run"
    proc = bench(scenario(tmp_path, 20.0), out, "--bus", str(spec), "--real-esc")
    csv = out / "telemetry.csv"
    deadline = time.monotonic() + 120
    while not (csv.exists() and csv.read_text().count("\n") > 200):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    esc.kill()
    code, summary, text = finish(proc, out)
    assert code == 3, text
    assert re.search(r"ESC \d \(node 2\d\) silent since t = \d+\.\d s", summary["error"]), summary["error"]
    assert "silent since" in text                                         # printed for the user too
    silent = [e for e in summary["events"] if e["kind"] == "esc_silent"]
    assert len(silent) == 1 and "wall_s" in silent[0] and 2.0 < silent[0]["time_s"] < 20.0
    tel = Telemetry.load(csv)
    assert 2.0 < tel["time_s"][-1] < 20.0                                  # the run did not go on to the end
    assert (out / "report.html").exists() and (out / "bus.log").exists()


def test_a_wrong_esc_index_ends_the_run_with_a_message_naming_the_esc(tmp_path, standin):
    spec = BusSpec.fresh_default()
    standin(spec, "--index-offset", "1")
    out = tmp_path / "run"
    code, summary, text = finish(bench(scenario(tmp_path, 3.0), out, "--bus", str(spec), "--real-esc"), out)
    assert code == 3, text
    assert re.search(r"ESC \d \(node 2\d\) reports esc_index \d, expected \d", summary["error"]), summary["error"]


def test_an_esc_reporting_health_error_is_an_event_and_a_failed_bound(tmp_path, standin):
    spec = BusSpec.fresh_default()
    standin(spec, "--thrusters", "3", "--health", "error")
    out = tmp_path / "run"
    code, summary, text = finish(bench(scenario(tmp_path, 3.0), out, "--bus", str(spec), "--real-esc", "3"), out)
    assert code == 1 and summary["error"] is None, text
    assert any(e["kind"] == "esc_health" and "ESC 3 (node 23) reports health ERROR" in e["detail"]
               for e in summary["events"])
    bound = [b for b in summary["bounds"] if b["name"] == "esc_health"][0]
    assert not bound["passed"] and bound["value"] == 2


def test_no_esc_on_the_bus_is_a_clear_message_after_the_start_up_wait(tmp_path):
    out = tmp_path / "run"
    spec = BusSpec.fresh_default()
    code, summary, text = finish(bench(scenario(tmp_path, 3.0, startup_timeout_s=1.5), out, "--bus", str(spec),
                                       "--controller", "none", "--real-esc", "1,3"), out)
    assert code == 3, text
    assert "no esc.Status from ESC 1 (node 21), ESC 3 (node 23) on the bus within 1.5 s" in summary["error"]


@pytest.mark.parametrize("value", ["5", "0", "1,1", "two"])
def test_real_esc_takes_thruster_numbers_1_to_4(tmp_path, value):
    out = tmp_path / "run"
    result = subprocess.run([sys.executable, "-m", "bench.cli", "run", str(scenario(tmp_path, 1.0)), "--out", str(out),
                             "-q", f"--real-esc={value}"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert f"--real-esc: expected thruster numbers 1-4, each once, comma-separated (e.g. 2 or 1,3), got '{value}'" \
        in result.stderr
    assert not out.exists()


def test_a_controller_crash_in_real_time_ends_the_run_with_exit_3(tmp_path):
    out = tmp_path / "run"
    crashing = f"timeout -s KILL 8 {sys.executable} -m bench.controller"
    code, summary, text = finish(bench(scenario(tmp_path, 40.0), out, "--realtime", "--controller", crashing), out)
    assert code == 3, text
    assert re.search(r"the controller exited with status -?\d+ at t = \d+\.\d\d s", summary["error"]), summary["error"]
    assert 0.0 < summary["sim_time_s"] < 40.0


def test_esc_check_spins_nothing_without_confirm(tmp_path):
    # "udp_multicast": a fresh default bus, hop_limit=0
    result = subprocess.run([sys.executable, "-m", "bench.cli", "esc-check", "--bus", "udp_multicast"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "add --confirm" in result.stderr
    assert "+0.00 -> +0.12 of full scale for 3 s" in result.stdout


def test_esc_check_measures_the_standins_curve_dead_band_and_lag(standin):
    spec = BusSpec.fresh_default()
    standin(spec, "--thrusters", "2", "--dead-band", "0.05", "--lag-s", "0.1")
    time.sleep(1.0)                                                        # the stand-in on the bus
    result = subprocess.run([sys.executable, "-m", "bench.cli", "esc-check", "--bus", str(spec), "--thrusters", "2",
                             "--confirm"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert "ESC 2 (node 22):" in out
    levels = {float(m[0]): (float(m[1]), float(m[2])) for m in
              re.findall(r"^\s+([+-]\d\.\d\d)\s+(-?\d+)\s+(-?\d+)\s", out, re.M)}
    assert set(levels) == {0.3, 0.5, -0.3, 0.0}
    expected_05 = 3000 * (0.5 - 0.05) / 0.95                               # the stand-in: linear above its dead band
    assert levels[0.5][1] == pytest.approx(expected_05, rel=0.03) and levels[0.0][1] == pytest.approx(0, abs=20)
    assert levels[-0.3][1] < 0
    dead_band = float(re.search(r"dead band: (\d\.\d+) of full scale", out).group(1))
    lag = float(re.search(r"lag to 63 %: (\d\.\d+) s", out).group(1))
    assert 0.03 < dead_band < 0.07 and 0.05 < lag < 0.3
