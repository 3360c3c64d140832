"""Real sweeps, small: the smoke sweep on the local pool, the same runs on a Dask LocalCluster
(byte-identical files), an interrupted sweep resumed, a run that aborts among others."""
from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from bench.cli import main
from bench.cosim.process import die_with_parent
from support.paths import ROOT

DESCENT = ROOT / "sweeps" / "descent.toml"


def short_sweep(tmp_path: Path, duration_s: float, body: str = "", seeds: int = 3, name: str = "short") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(f'[sweep]\nname = "{name}"\nscenarios = ["{DESCENT}"]\nseed = 3\nseeds = {seeds}\nreports = false\n'
                    f'[set]\n"scenario.duration_s" = {duration_s}\n{body}')
    return path


def test_the_smoke_sweep_on_the_local_pool(tmp_path, capsys):
    out = tmp_path / "smoke"
    assert main(["sweep", str(ROOT / "sweeps" / "smoke.toml"), "--out", str(out), "--workers", "2", "-q"]) == 0
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["status"] == "complete" and doc["finished"] == doc["planned"] == 6
    assert doc["counts"] == {"pass": 6, "fail": 0, "error": 0}
    (req,) = doc["requirements"]
    assert req["kind"] == "pass_rate" and req["passed_runs"] == 6 and req["ci"][0] == pytest.approx(0.6097, abs=1e-4)
    assert ({r["varied"]["plant.tether_k"] for r in doc["runs"]} == {0.03, 0.08}
            and len({r["seed"] for r in doc["runs"]}) == 6)
    for r in doc["runs"]:
        run_dir = out / r["dir"]
        assert r["metrics"]["rmse_depth_m"] > 0 and r["sim_time_s"] == pytest.approx(20.0)
        assert all((run_dir / f).exists()
                   for f in ("scenario.toml", "telemetry.csv", "bus.log", "summary.json", "junit.xml", "result.json"))
        assert not (run_dir / "report.html").exists()          # per-run reports on request (reports = true)
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 7 and "plant.tether_k" in rows[0].split(",") and "rmse_depth_m" in rows[0].split(",")
    junit = ET.parse(out / "junit.xml").getroot()
    assert [s.get("name") for s in junit] == ["smoke.descent", "smoke.requirements"]
    assert len(junit[0].findall("testcase")) == 6 and junit[0].get("failures") == "0"
    html = (out / "report.html").read_text()
    assert 'href="runs/descent-0000/summary.json"' in html and "data:image/png;base64" in html
    printed = capsys.readouterr().out
    assert "FAIL" not in printed
    share = re.search(r"(\d+) % of the workers' wall time in the runs' loops", printed)
    loops = sum(r["loop_wall_s"] for r in doc["runs"])
    assert share is not None and 0 < int(share.group(1)) <= 100 and loops > 0     # printed, from the runs' loops
    # any run reruns alone from its folder, with the same result
    first = doc["runs"][0]
    assert main(["run", str(out / first["dir"] / "scenario.toml"), "--out", str(tmp_path / "rerun"), "-q"]) == 0
    assert (tmp_path / "rerun" / "telemetry.csv").read_bytes() == (out / first["dir"] / "telemetry.csv").read_bytes()


def test_a_dask_local_cluster_gives_the_files_of_the_local_pool(tmp_path):
    pytest.importorskip("distributed")
    path = short_sweep(tmp_path, 4.0, '[grid]\n"plant.tether_k" = [0.03, 0.08]\n')
    local, dask = tmp_path / "local", tmp_path / "dask"
    status = main(["sweep", str(path), "--out", str(local), "--workers", "2", "-q"])   # 4 s: the descent bounds fail
    assert main(["sweep", str(path), "--out", str(dask), "--cluster", "local", "--workers", "2", "-q"]) == status == 1
    doc = json.loads((dask / "sweep.json").read_text())
    assert doc["finished"] == 6 and "LocalCluster" in doc["engine"] and "127.0.0.1" in doc["engine"]
    assert doc["counts"]["error"] == 0 and json.loads((local / "sweep.json").read_text())["counts"] == doc["counts"]
    for run in sorted((local / "runs").iterdir()):
        for name in ("telemetry.csv", "bus.log"):
            assert (run / name).read_bytes() == (dask / "runs" / run.name / name).read_bytes(), (run.name, name)
    assert json.loads((dask / "runs" / "descent-0000" / "summary.json").read_text())["scenario_file"] == \
        str(dask / "runs" / "descent-0000" / "scenario.toml")


def _children_of(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    kids = [int(p) for p in text.split()]
    return kids + [g for k in kids for g in _children_of(k)]


def _running(pid: int) -> bool:
    """The process exists and is not a zombie (read from /proc)."""
    try:
        return "zombie" not in Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_an_interrupted_sweep_resumes_with_only_the_missing_runs(tmp_path):
    path = short_sweep(tmp_path, 6.0, seeds=6)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "sweep", str(path), "--out", str(out), "--workers", "1",
                             "-q"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=die_with_parent())
    try:
        deadline = time.monotonic() + 240
        while len(list(out.glob("runs/*/result.json"))) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        descendants = _children_of(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 3, err.decode()
    doc = json.loads((out / "sweep.json").read_text())
    done = sorted(p.parent.name for p in out.glob("runs/*/result.json"))
    assert doc["status"] == "interrupted" and 2 <= doc["finished"] < 6
    assert sorted(r["id"] for r in doc["runs"]) == done and all(r["verdict"] != "error" for r in doc["runs"])
    def left() -> list[int]:
        return [pid for pid in descendants if _running(pid)]
    deadline = time.monotonic() + 30.0                  # a process killed a moment ago may still be exiting
    while left() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not left()                                   # no worker, no controller left
    before = {name: (out / "runs" / name / "telemetry.csv").stat().st_mtime_ns for name in done}
    assert main(["sweep", str(path), "--out", str(out), "--resume", "--workers", "2", "-q"]) == 1   # 6 s: bounds fail
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["status"] == "complete" and doc["finished"] == 6 and doc["counts"]["error"] == 0
    assert {name: (out / "runs" / name / "telemetry.csv").stat().st_mtime_ns for name in done} == before


def test_a_run_that_aborts_is_an_error_of_the_sweep_not_its_end(tmp_path, capsys):
    path = short_sweep(tmp_path, 3.0, '[grid]\n"run.controller" = ["default", "true"]\n'
                       '[[require]]\nbound = "no hard floor impact"\npass_rate_min = 0.1\n', seeds=1)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "-q"]) == 1
    doc = json.loads((out / "sweep.json").read_text())
    by_controller = {r["varied"]["run.controller"]: r for r in doc["runs"]}
    assert by_controller["default"]["verdict"] == "fail"             # 3 s of descent: its RMS bounds fail
    assert by_controller["true"]["verdict"] == "error" and by_controller["true"]["error"]
    assert doc["requirements"][0]["passed_runs"] == 1 and not doc["requirements"][0]["passed"]   # 1 of 2: lower 9.5 %
    junit = ET.parse(out / "junit.xml").getroot()
    assert len(junit[0].findall("testcase/error")) == 1


def test_bench_run_with_several_scenarios_is_a_suite(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    text = DESCENT.read_text().replace("duration_s = 20.0", "duration_s = 3.0")
    a.write_text(text)
    b.write_text(text.replace('name = "descent"', 'name = "descent_b"'))
    out = tmp_path / "suite"
    assert main(["run", str(a), str(b), "--out", str(out), "-q"]) == 1          # 3 s of descent: bounds fail
    doc = json.loads((out / "sweep.json").read_text())
    assert sorted(r["id"] for r in doc["runs"]) == ["descent-0000", "descent_b-0000"]
    assert main(["run", str(tmp_path), "--out", str(tmp_path / "folder"), "-q", "--seed", "4"]) == 1
    assert {r["seed"] for r in json.loads((tmp_path / "folder" / "sweep.json").read_text())["runs"]} == {4}


def _ppid(pid: int) -> int | None:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("PPid:")))


def test_a_lost_worker_s_run_is_run_again(tmp_path):
    path = short_sweep(tmp_path, 8.0, seeds=2)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "sweep", str(path), "--out", str(out), "--workers", "1",
                             "-q"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=die_with_parent())
    try:
        deadline, worker = time.monotonic() + 240, None
        while worker is None and proc.poll() is None and time.monotonic() < deadline:
            for pid in _children_of(proc.pid):               # a controller's parent is the pool's worker
                try:
                    if b"bench.controller" in Path(f"/proc/{pid}/cmdline").read_bytes():
                        worker = _ppid(pid)
                except OSError:
                    pass
            time.sleep(0.05)
        assert worker is not None
        signal_sent = subprocess.run(["kill", "-KILL", str(worker)]).returncode
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert signal_sent == 0 and proc.returncode in (0, 1), err.decode()
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["status"] == "complete" and doc["finished"] == 2 and doc["counts"]["error"] == 0
    # the killed run, and the one queued behind it in the broken pool, were submitted again
    assert max(r["attempts"] for r in doc["runs"]) == 2
