"""A USB-serial CAN adapter on the desk, without hardware: the SLCAN stand-in (bench/hil/slcan_adapter.py)
on a pseudo-terminal, bridged to a fresh classic virtual bus (hop limit 0) where the controller and the
ESC stand-ins run as separate processes, as a user would start them."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from bench.canbus.bus import BusSpec
from bench.cosim.process import die_with_parent
from support.processes import quiet_scenario


def scenario(tmp_path: Path, duration_s: float, **run: float) -> Path:
    """The quiet carry lasting ``duration_s``, with ``[run]`` keys set."""
    path = quiet_scenario(tmp_path, duration_s, timeout_s=run.pop("lockstep_timeout_s", 5.0))
    text = path.read_text()
    for key, value in run.items():
        text, found = re.subn(rf"(?m)^{key} = .*$", f"{key} = {value}", text)
        if not found:
            text = text.replace("[run]\n", f"[run]\n{key} = {value}\n", 1)
    path.write_text(text)
    return path


class SerialRig:
    """The adapter (``--stats`` in ``tmp_path``) and the processes behind it; ``slcan`` is the bench's ``--bus``."""

    def __init__(self, tmp_path: Path, *adapter_args: str, bitrate: int = 1_000_000):
        self.tmp = tmp_path
        self.virtual = BusSpec.fresh_default(fd=False)
        self.stats_path = tmp_path / "adapter.json"
        self.processes: list[subprocess.Popen] = []
        self.adapter = self.start("-m", "bench.hil.slcan_adapter", "--bus", str(self.virtual),
                                  "--stats", str(self.stats_path), *adapter_args, stdout=subprocess.PIPE)
        self.pty = self.adapter.stdout.readline().strip()
        assert self.pty.startswith("/dev/"), self.adapter.communicate(timeout=10)
        # sleep_after_open=0: python-can's slcan waits 2 s after opening a port for a real USB device
        self.slcan = f"slcan:{self.pty},bitrate={bitrate},sleep_after_open=0"

    def start(self, *argv: str, **kwargs) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, *argv], preexec_fn=die_with_parent(), text=True, **kwargs)
        self.processes.append(proc)
        return proc

    def controller(self) -> subprocess.Popen:
        log = open(self.tmp / "controller.log", "w")
        return self.start("-m", "bench.controller", "--bus", str(self.virtual), stderr=log)

    def escs(self, *args: str) -> subprocess.Popen:
        return self.start("-m", "bench.hil.esc_standin", "--bus", str(self.virtual), "--rpm-full-scale", "3000",
                          "--status-hz", "20", *args)

    def unplug(self) -> None:
        """The adapter pulled out of its USB port: killed, its pty gone at once."""
        self.adapter.kill()
        self.adapter.wait(10)

    def stats(self) -> dict:
        """The adapter's counters (after :meth:`close`)."""
        return json.loads(self.stats_path.read_text())

    def close(self) -> None:
        for proc in reversed(self.processes):
            if proc.poll() is None:
                proc.terminate()
            proc.wait(20)
            if proc.stdout is not None:
                proc.stdout.close()

    def __enter__(self) -> SerialRig:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def bench_run(scenario_path: Path, out: Path, bus: str, *args: str, timeout_s: float = 240) -> tuple[int, dict, str]:
    """``bench run`` as a user starts it; (exit status, summary.json, stdout + stderr)."""
    proc = subprocess.run([sys.executable, "-m", "bench.cli", "run", str(scenario_path), "--out", str(out), "-q",
                           "--bus", bus, *args], capture_output=True, text=True, timeout=timeout_s,
                          preexec_fn=die_with_parent())
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    return proc.returncode, summary, proc.stdout + proc.stderr
