"""Faults done to the processes: the controller killed or frozen from outside, the bench
interrupted (SIGINT, SIGTERM); and after every run, failed or not, no orphan process and
no socket left behind.

``bench run`` runs as a subprocess here, as a user starts it; processes and sockets are
read from /proc (Linux).
"""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from support.processes import (FAULTS, BenchProcess, alive, bound_udp_ports, bus_port, children,
                               quiet_scenario, session_members, socket_fds)

from bench.canbus.log import LogError, decode_log
from bench.cosim.runner import RunOptions, run_scenario
from bench.telemetry.table import Telemetry
from bench.scenario.loader import load

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")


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
