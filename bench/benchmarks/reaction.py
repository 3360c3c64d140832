"""Reaction times on the wall clock: how long ``bench run`` takes to end a run that cannot go on.

``bench benchmark reaction`` starts ``bench run`` as a user does (a subprocess, a 120 s
scenario with a 1 s lockstep timeout), lets it step, then:

* kills the controller (SIGKILL): the bench should notice at its next poll (exit 3);
* freezes the controller (SIGSTOP): the bench waits out the lockstep timeout (exit 3);
* interrupts the bench (SIGINT, SIGTERM): it ends the controller and writes its files (exit 3);

and prints, for each, the wall time from the action to the bench's exit.  These are
figures to compare across commits and machines (a loaded machine stretches them), not
pass/fail checks.  Linux only: the controller is found in /proc.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LOCKSTEP_TIMEOUT_S = 1.0


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
        except OSError:
            continue
        if int(stat[stat.rindex(")") + 2:].split()[1]) == pid and b"bench.controller" in cmdline:
            out.append(int(entry))
    return out


def _scenario(folder: Path) -> Path:
    """The fault scenarios' short carry without its fault, lasting 120 s."""
    from ..scenario import loader
    source = Path(loader.__file__).resolve().parents[2] / "scenarios" / "faults" / "esc_errors.toml"
    text = source.read_text()
    text = text[:text.index("[[faults]]")] + text[text.index("[[bounds]]"):]
    text = re.sub(r"(?m)^duration_s = .*$", "duration_s = 120.0", text)
    text = re.sub(r"(?m)^lockstep_timeout_s = .*$", f"lockstep_timeout_s = {LOCKSTEP_TIMEOUT_S}", text)
    path = folder / "reaction.toml"
    path.write_text(text)
    return path


def _one(action: str, scenario: Path, out: Path) -> tuple[float, int]:
    """Wall seconds from ``action`` to the bench's exit, and its exit status."""
    bench = subprocess.Popen([sys.executable, "-m", "bench.cli", "run", str(scenario), "--out", str(out), "-q"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        csv, deadline = out / "telemetry.csv", time.monotonic() + 120.0
        controller = []
        while time.monotonic() < deadline and bench.poll() is None:
            controller = controller or _children(bench.pid)
            if controller and csv.exists() and csv.stat().st_size > 100_000:
                break
            time.sleep(0.05)
        else:
            raise RuntimeError("the bench did not start stepping")
        t0 = time.monotonic()
        if action == "controller SIGKILL":
            os.kill(controller[0], signal.SIGKILL)
        elif action == "controller SIGSTOP":
            os.kill(controller[0], signal.SIGSTOP)
        else:
            bench.send_signal(signal.SIGINT if action == "bench SIGINT" else signal.SIGTERM)
        status = bench.wait(60.0)
        return time.monotonic() - t0, status
    finally:
        if bench.poll() is None:
            bench.kill()
            bench.wait()


def run(repeats: int = 3) -> dict[str, list[float]]:
    if not Path("/proc/self/stat").exists():
        print("reaction: needs /proc (Linux)")
        return {}
    figures: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="bench-reaction-") as tmp:
        scenario = _scenario(Path(tmp))
        for action in ("controller SIGKILL", "controller SIGSTOP", "bench SIGINT", "bench SIGTERM"):
            times = []
            for k in range(repeats):
                took, status = _one(action, scenario, Path(tmp) / f"{action.replace(' ', '-')}-{k}")
                times.append(took)
                if status != 3:
                    print(f"reaction  {action}: exit status {status}, expected 3")
            figures[action] = times
            note = f" (lockstep timeout {LOCKSTEP_TIMEOUT_S:g} s)" if action == "controller SIGSTOP" else ""
            print(f"reaction  {action:<20s} -> bench exits in "
                  f"{' / '.join(f'{t:.2f}' for t in times)} s{note}")
    return figures


if __name__ == "__main__":
    run()
