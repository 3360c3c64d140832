"""Signals: a second SIGINT/SIGTERM during the teardown hurries it (the
controller SIGKILLed at once), never skips killing the controller or writing summary.json; an
interrupted run exits 3.  Through a real bench process and a controller that ignores SIGTERM."""
from __future__ import annotations

import json
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.cosim.process import die_with_parent
from support.processes import alive, children, quiet_scenario

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")

#: The shipped controller, deaf to SIGTERM: the bench's teardown waits its grace, then SIGKILLs it.
DEAF = ("import runpy, signal, sys; signal.signal(signal.SIGTERM, signal.SIG_IGN); "
        "real = signal.signal; signal.signal = lambda s, h: real(s, signal.SIG_IGN if s == signal.SIGTERM else h); "
        "sys.argv = ['bench.controller'] + sys.argv[1:]; runpy.run_module('bench.controller', run_name='__main__')")


def deaf_scenario(tmp_path: Path) -> Path:
    path = quiet_scenario(tmp_path, 120.0, timeout_s=5.0)
    command = f"{shlex.quote(sys.executable)} -c {shlex.quote(DEAF)}"
    text = re.sub(r"(?m)^\[run\]$", f"[run]\ncontroller = '''{command}'''", path.read_text(), count=1)
    path.write_text(text)
    return path


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_second_signal_hurries_the_teardown_and_still_writes_the_summary(tmp_path, sig):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(deaf_scenario(tmp_path)), "--out",
                             str(out), "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=die_with_parent())
    controller = None
    try:
        deadline = time.monotonic() + 90
        while not ((out / "telemetry.csv").exists() and (out / "telemetry.csv").read_text().count("\n") > 200):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        controller = children(proc.pid)[0]
        proc.send_signal(sig)
        time.sleep(0.5)                      # the teardown waits for the deaf controller (2 s of grace)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 3, err
    assert f"signal {int(sig)} again: the controller killed now" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "error" and summary["error"].startswith("interrupted")
    assert summary["counters"]["controller_exit_code"] == -signal.SIGKILL
    assert not alive(controller)
