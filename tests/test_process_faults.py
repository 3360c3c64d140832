"""Faults done to the processes: the controller killed or frozen from outside, the bench
interrupted (SIGINT, SIGTERM); and after every run, failed or not, no orphan process and
no socket left behind.

``bench run`` runs as a subprocess here, as a user starts it; processes and sockets are
read from /proc (Linux).
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.canbus.log import LogError, decode_log
from bench.cosim.process import die_with_parent
from bench.cosim.runner import RunOptions, run_scenario
from bench.report.telemetry import Telemetry
from bench.scenario.loader import load

FAULTS = Path(__file__).resolve().parent.parent / "scenarios" / "faults"
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")


# ---------------------------------------------------------------------- /proc helpers
def _stat(pid: int) -> tuple[str, int, int] | None:
    """(state, ppid, session id) of a process, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2:].split()
    return fields[0], int(fields[1]), int(fields[3])


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except (FileNotFoundError, ProcessLookupError):
        return b""


def processes() -> dict[int, tuple[str, int, int]]:
    out = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (st := _stat(int(entry))) is not None:
            out[int(entry)] = st
    return out


def alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] != "Z"


def children(pid: int) -> list[int]:
    return [p for p, (state, ppid, _) in processes().items() if ppid == pid and state != "Z"]


def session_members(sid: int) -> list[int]:
    return [p for p, (state, _, s) in processes().items() if s == sid and state != "Z"]


def bound_udp_ports() -> set[int]:
    ports = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            ports.add(int(line.split()[1].rsplit(":", 1)[1], 16))
    return ports


def socket_fds() -> int:
    count = 0
    for fd in os.listdir("/proc/self/fd"):
        try:
            count += os.readlink(f"/proc/self/fd/{fd}").startswith("socket:")
        except FileNotFoundError:
            pass
    return count


def bus_port(summary: dict) -> int:
    return int(re.search(r"\]:(\d+)", summary["bus"]).group(1))


# ---------------------------------------------------------------------- a bench run as a user starts it
def quiet_scenario(tmp_path: Path, duration_s: float, timeout_s: float = 1.0) -> Path:
    """The fault scenarios' short carry, without its fault, lasting ``duration_s``."""
    text = (FAULTS / "esc_errors.toml").read_text()
    text = text[:text.index("[[faults]]")] + text[text.index("[[bounds]]"):]
    text = re.sub(r"(?m)^duration_s = 16.0$", f"duration_s = {duration_s}", text)
    text = re.sub(r"(?m)^lockstep_timeout_s = .*$", f"lockstep_timeout_s = {timeout_s}", text)
    path = tmp_path / "quiet.toml"
    path.write_text(text)
    return path


class BenchProcess:
    """``bench run SCENARIO --out DIR -q`` as a child process, with its controller found in /proc."""

    def __init__(self, scenario: Path, out: Path):
        self.out = out
        self.proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario), "--out", str(out), "-q"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     preexec_fn=die_with_parent())
        self.controller_pid: int | None = None

    def wait_stepping(self, rows: int = 300, timeout_s: float = 60.0) -> None:
        """Until telemetry.csv has ``rows`` rows (the lockstep runs) and the controller is known."""
        deadline = time.monotonic() + timeout_s
        csv = self.out / "telemetry.csv"
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, self.proc.communicate()
            if self.controller_pid is None:        # not the C compiler of an FMU build: the controller
                kids = [p for p in children(self.proc.pid) if b"bench.controller" in _cmdline(p)]
                self.controller_pid = kids[0] if kids else None
            if self.controller_pid and csv.exists() and csv.read_text().count("\n") > rows:
                return
            time.sleep(0.05)
        raise AssertionError("the bench did not start stepping")

    def wait(self, timeout_s: float = 30.0) -> tuple[int, float]:
        """(exit status, wall seconds it took)."""
        t0 = time.monotonic()
        self.proc.wait(timeout_s)
        self.stdout, self.stderr = self.proc.communicate()
        return self.proc.returncode, time.monotonic() - t0

    def summary(self) -> dict:
        return json.loads((self.out / "summary.json").read_text())

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def bench(tmp_path):
    started = []

    def start(duration_s: float = 120.0, timeout_s: float = 1.0) -> BenchProcess:
        b = BenchProcess(quiet_scenario(tmp_path, duration_s, timeout_s), tmp_path / f"run{len(started)}")
        started.append(b)
        return b
    yield start
    for b in started:                       # a failed test must not leave a bench running
        b.kill()
        if b.controller_pid and alive(b.controller_pid):
            os.kill(b.controller_pid, signal.SIGKILL)


def assert_clean_after(b: BenchProcess) -> None:
    """No orphan (nothing of the controller's session, no child of the bench), the bus port released."""
    deadline = time.monotonic() + 2.0
    while session_members(b.controller_pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert session_members(b.controller_pid) == []
    assert children(b.proc.pid) == []
    assert bus_port(b.summary()) not in bound_udp_ports()


def assert_files_complete(out: Path, up_to_s: float) -> Telemetry:
    """summary.json, telemetry.csv and the CAN log are there, readable, and reach the fault."""
    tm = Telemetry.load(out / "telemetry.csv")
    assert not tm.truncated and len(tm) > 100
    last = tm.time_s[-1]
    assert last == pytest.approx(up_to_s, abs=0.011)
    decoded = list(decode_log(out / "bus.log"))
    assert not [i for _, i in decoded if isinstance(i, LogError)]
    assert decoded[-1][0] >= last
    assert (out / "controller.log").read_text()
    return tm


# ---------------------------------------------------------------------- the controller dies or hangs
# Reaction times on the wall clock are figures of `bench benchmark reaction`, not asserted here:
# a loaded 2-core machine stretches them.  The bound below only says the bench did not hang.
HANG_S = 60.0


def test_controller_killed_mid_run_ends_the_bench_with_status_3(bench):
    b = bench()
    b.wait_stepping()
    os.kill(b.controller_pid, signal.SIGKILL)
    status, took_s = b.wait(HANG_S)
    assert status == 3, b.stderr
    s = b.summary()
    assert s["verdict"] == "error" and "exited with status -9" in s["error"]
    assert "verdict: ERROR" in b.stdout
    assert_files_complete(b.out, s["sim_time_s"] - 0.01)
    assert_clean_after(b)


def test_controller_that_stops_answering_ends_the_bench_after_the_lockstep_timeout(bench):
    b = bench(timeout_s=1.0)
    b.wait_stepping()
    os.kill(b.controller_pid, signal.SIGSTOP)
    status, took_s = b.wait(HANG_S)
    assert status == 3, b.stderr
    assert took_s >= 1.0                     # not before the lockstep timeout
    s = b.summary()
    assert s["verdict"] == "error" and "lockstep timeout" in s["error"]
    assert s["counters"]["controller_exit_code"] == 0          # SIGCONT + SIGTERM: it ended cleanly
    assert_files_complete(b.out, s["sim_time_s"] - 0.01)
    assert_clean_after(b)


# ---------------------------------------------------------------------- the bench is interrupted
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_bench_ends_its_controller_flushes_its_logs_and_releases_the_port(bench, sig):
    b = bench()
    b.wait_stepping()
    b.proc.send_signal(sig)
    status, _ = b.wait(HANG_S)
    assert status == 3, b.stderr
    s = b.summary()
    assert s["verdict"] == "error" and s["error"].startswith("interrupted")
    assert s["counters"]["controller_exit_code"] == 0
    assert_files_complete(b.out, s["sim_time_s"] - 0.01)
    assert_clean_after(b)


# ---------------------------------------------------------------------- every run leaves nothing behind
@pytest.mark.parametrize("scenario", ["esc_errors", "controller_kill"])
def test_a_run_in_process_leaves_no_child_and_no_socket(tmp_path, scenario):
    before_children, before_sockets = children(os.getpid()), socket_fds()
    outcome = run_scenario(load(FAULTS / f"{scenario}.toml"),
                           RunOptions(out_dir=tmp_path / "run", progress=False, report=False))
    assert outcome.exit_status in (0, 3)
    assert children(os.getpid()) == before_children
    assert socket_fds() == before_sockets
    assert bus_port(outcome.summary) not in bound_udp_ports()


def test_a_sigkilled_bench_leaves_no_controller_behind(bench):
    """The kernel ends the controller when the bench dies (PR_SET_PDEATHSIG): no orphan even
    when the bench gets no chance to clean up."""
    b = bench()
    b.wait_stepping()
    controller = b.controller_pid
    b.proc.kill()
    b.proc.wait(HANG_S)
    deadline = time.monotonic() + HANG_S
    while alive(controller) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not alive(controller)
    assert session_members(controller) == []
