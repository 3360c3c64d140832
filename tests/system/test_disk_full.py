"""Disk and logs, through a real bench process: a full disk (a 2 MB tmpfs) ends
the run with exit 3 naming the path, summary.json complete, telemetry rows whole; a controller
that prints without end has its controller.log capped with a marker."""
from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from bench.cosim.process import die_with_parent
from bench.telemetry.table import Telemetry
from support.processes import quiet_scenario


def bench(scenario: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench.cli", "run", str(scenario), "--out", str(out), "-q"],
                          capture_output=True, text=True, timeout=300, preexec_fn=die_with_parent())


@pytest.fixture
def small_disk(tmp_path):
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)],
                                           capture_output=True).returncode:
        pytest.skip("cannot mount a 2 MB tmpfs here (needs root)")
    yield mnt
    subprocess.run(["umount", str(mnt)], check=True)


def test_a_full_disk_ends_the_run_with_status_3_naming_the_path(tmp_path, small_disk):
    out = small_disk / "run"
    run = bench(quiet_scenario(tmp_path, 60.0, timeout_s=5.0), out)
    assert run.returncode == 3, run.stderr[-2000:]
    assert "Traceback" not in run.stderr and "internal error" not in run.stdout + run.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "error"
    assert summary["error"].startswith(f"cannot write {out}") and "No space left on device" in summary["error"]
    assert f"error: cannot write {out}" in run.stdout                      # the table and the verdict printed
    text = (out / "telemetry.csv").read_bytes()
    assert text.endswith(b"\n") and 100 < text.count(b"\n")                 # no row cut in the middle
    assert not Telemetry.load(out / "telemetry.csv").truncated


#: The shipped controller, printing 200 bytes a millisecond beside its work.
CHATTY = ("import runpy, sys, threading, time\n"
          "def chat():\n"
          "    while True:\n"
          "        print('x' * 199, flush=True); time.sleep(0.001)\n"
          "threading.Thread(target=chat, daemon=True).start()\n"
          "sys.argv = ['bench.controller'] + sys.argv[1:]\n"
          "runpy.run_module('bench.controller', run_name='__main__')\n")


def test_controller_log_is_capped_with_a_marker(tmp_path):
    path = quiet_scenario(tmp_path, 3.0, timeout_s=5.0)
    command = f"{shlex.quote(sys.executable)} -c {shlex.quote(CHATTY)}"
    text = re.sub(r"(?m)^\[run\]$", f"[run]\ncontroller = '''{command}'''\ncontroller_log_max_bytes = 20000",
                  path.read_text(), count=1)
    path.write_text(text)
    run = bench(path, tmp_path / "run")
    assert run.returncode == 0, run.stderr[-2000:]
    log = (tmp_path / "run" / "controller.log").read_bytes()
    marker = b"[bench: controller.log cut at 20000 bytes"
    assert log.count(marker) == 1 and log.index(marker) == 20001         # after the newline the cut added
    assert len(log) < 20000 + 200
