"""A sweep killed outright (SIGKILL: no handler runs) leaves no pool worker and no controller behind:
the workers are the sweep's own children and die with it (PR_SET_PDEATHSIG), their controllers with them."""
from __future__ import annotations

import os
import subprocess
import sys
import time
import uuid
from pathlib import Path

from bench.cosim.process import die_with_parent

MARK = "UDROBOT_TEST_SWEEP_MARK"


def marked(mark: str) -> list[tuple[int, str]]:
    """The processes (pid, command line) whose environment carries ``mark``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if f"{MARK}={mark}".encode() in (entry / "environ").read_bytes().split(b"\0"):
                found.append((int(entry.name), (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()))
        except OSError:
            continue
    return found


def test_a_sigkilled_sweep_leaves_no_worker_and_no_controller(tmp_path):
    sweep = tmp_path / "kill.toml"
    sweep.write_text('[sweep]\nname = "kill"\nscenarios = ["ball"]\nseed = 1\n'
                     'seeds = 4\nreports = false\n[set]\n"scenario.duration_s" = 300.0\n')
    mark = uuid.uuid4().hex
    proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "sweep", str(sweep), "--workers", "2", "-q",
                             "--out", str(tmp_path / "out")], env={**os.environ, MARK: mark},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=die_with_parent())
    try:
        deadline = time.monotonic() + 120.0
        while sum("bench.controller" in cmd for _, cmd in marked(mark)) < 2:
            assert proc.poll() is None, "the sweep ended before its runs started"
            assert time.monotonic() < deadline, f"no two controllers running: {marked(mark)}"
            time.sleep(0.2)
        assert len(marked(mark)) >= 5                  # the sweep, two workers, two controllers
    finally:
        proc.kill()
        proc.wait(10)
    deadline = time.monotonic() + 30.0
    while (left := marked(mark)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert left == [], f"left behind by a killed sweep: {left}"
