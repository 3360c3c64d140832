"""Bench processes run as a user runs them, and what the kernel says about them (/proc)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from bench.cosim.process import die_with_parent
from bench.scenario import scenarios_dir

FAULTS = scenarios_dir() / "faults"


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
