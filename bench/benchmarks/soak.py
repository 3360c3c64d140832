"""Soak: a long run (one hour of simulated time by default) watching memory and file descriptors.

``bench benchmark soak`` (or ``python -m bench.benchmarks.soak [SIM_SECONDS] [SCENARIO]``)
runs the scenario (the ball procedure, then hovering) stretched to ``sim_seconds``,
quietly and without a report, and prints the resident memory (VmRSS of
/proc/PID/status) and the open file descriptors (/proc/PID/fd) of the bench and of
the controller process, at the start and the end.  Targets: memory growth < 20 MB,
no file-descriptor growth.

"Start" of the run is the first sample once the loop is stepping (the FMU is loaded,
the bus open, the controller started); growth is end minus start.  Before/after the
whole run are printed too: the descriptors must come back to their count.
Linux only (/proc).  The wall clock paces the sampling only; the run is lockstep.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

TARGET_GROWTH_MB = 20.0


def rss_mb(pid: int | str = "self") -> float | None:
    """Resident set size (MB) of a process, None if it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def open_fds(pid: int | str = "self") -> int | None:
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except (FileNotFoundError, ProcessLookupError):
        return None


def steady_fds(pid: int | str = "self", looks: int = 5, gap_s: float = 0.002) -> int | None:
    """Open descriptors of a process that stay open: the fewest of a few looks ``gap_s`` apart.
    A descriptor the stepping loop holds for an instant (summary.json rewritten, a socket
    duplicated to read its options) is not a leak and would make one look disagree with the
    next; a leaked one is in every look."""
    counts = []
    for i in range(looks):
        if i:
            time.sleep(gap_s)
        counts.append(open_fds(pid))
        if counts[-1] is None:
            return None
    return min(counts)


def child_pids(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                text = Path(f"/proc/{entry}/stat").read_text()
            except (FileNotFoundError, ProcessLookupError):
                continue
            if int(text[text.rindex(")") + 2:].split()[1]) == pid:
                out.append(int(entry))
    return out


class Sampler(threading.Thread):
    """Samples (RSS MB, fds) of this process and of its first child (the controller) every
    ``period_s`` of wall time, while ``progress`` (telemetry.csv) grows: while the loop steps."""

    def __init__(self, progress: Path, period_s: float = 2.0):
        super().__init__(name="soak-sampler", daemon=True)
        self.progress = progress
        self.period_s = period_s
        self._size = 0
        self._pending: tuple | None = None
        self._pending_size = 0
        self.bench: list[tuple[float, int]] = []
        self.controller: list[tuple[float, int]] = []
        self._done = threading.Event()

    def run(self) -> None:
        while not self._done.wait(self.period_s):
            self.sample()

    def sample(self) -> None:
        """One look.  A sample is taken when the file grew since the last look (the loop is stepping)
        and kept once the file has grown again after it (the loop went on stepping: not the start,
        nor the run being written up).  The file grows a block of rows at a time, so on a loaded
        machine many looks pass between two growths: a pending sample waits for the next one.
        The file must be open in this process before and after the count (the recorder holds it
        open while the loop steps): a look racing the end of the run counts nothing."""
        try:
            size = self.progress.stat().st_size
        except FileNotFoundError:
            return
        if self._pending is not None and size > self._pending_size:
            self.bench.append(self._pending[0])
            if self._pending[1] is not None:
                self.controller.append(self._pending[1])
            self._pending = None
        if self._size and size > self._size and self._pending is None and self._recording():
            kids = child_pids(os.getpid())
            controller = (rss_mb(kids[0]), steady_fds(kids[0])) if kids else None
            pending = ((rss_mb(), steady_fds()), controller if controller and controller[0] is not None else None)
            if self._recording():                # still open after the count: the loop had not ended meanwhile
                self._pending, self._pending_size = pending, size
        self._size = size

    def _recording(self) -> bool:
        """The progress file is open in this process (the recorder holds it while the loop steps)."""
        target = str(self.progress.resolve())
        for fd in os.listdir("/proc/self/fd"):
            with contextlib.suppress(OSError):
                if os.readlink(f"/proc/self/fd/{fd}") == target:
                    return True
        return False

    def stop(self) -> None:
        self._done.set()
        self.join()


def run(sim_seconds: float = 3600.0, scenario: str = "ball", sample_s: float = 2.0) -> dict:
    from ..scenario.resolve import resolve_scenario
    from ..cosim.runner import RunOptions, run_scenario
    from ..fmu import ensure_built
    from ..scenario.loader import load

    s = load(resolve_scenario(scenario))
    s = dataclasses.replace(s, info=dataclasses.replace(s.info, duration_s=float(sim_seconds)))
    ensure_built()                                   # a first build is not part of the run
    before = rss_mb(), steady_fds()
    with tempfile.TemporaryDirectory(prefix="bench-soak-") as tmp:
        sampler = Sampler(Path(tmp) / "telemetry.csv", sample_s)
        sampler.start()
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stdout(io.StringIO()):        # the bounds table: not a soak figure
                outcome = run_scenario(s, RunOptions(out_dir=Path(tmp), progress=False, report=False))
        finally:
            sampler.stop()
        wall = time.perf_counter() - t0
        log_mb = sum(f.stat().st_size for f in Path(tmp).iterdir()) / 1e6
    after = rss_mb(), steady_fds()
    b, c = sampler.bench, sampler.controller
    figures = {
        "scenario": s.name, "sim_time_s": outcome.summary["sim_time_s"], "wall_s": round(wall, 1),
        "verdict": outcome.summary["verdict"], "files_mb": round(log_mb, 1),
        "bench_rss_mb": (b[0][0], b[-1][0]) if b else (None, None),
        "bench_fds": (b[0][1], b[-1][1]) if b else (None, None),
        "bench_before_after": {"rss_mb": (before[0], after[0]), "fds": (before[1], after[1])},
        "controller_rss_mb": (c[0][0], c[-1][0]) if c else (None, None),
        "controller_fds": (c[0][1], c[-1][1]) if c else (None, None),
        "samples": len(b),
    }
    figures["bench_growth_mb"] = _growth(figures["bench_rss_mb"])
    figures["controller_growth_mb"] = _growth(figures["controller_rss_mb"])
    _print(figures)
    return figures


def _growth(pair) -> float | None:
    return None if None in pair else round(pair[1] - pair[0], 2)


def _print(f: dict) -> None:
    rtf = f["sim_time_s"] / f["wall_s"] if f["wall_s"] else float("nan")
    print(f"soak {f['scenario']}: {f['sim_time_s']:.0f} s simulated in {f['wall_s']:.0f} s ({rtf:.1f}x real time), "
          f"verdict {f['verdict']}, {f['files_mb']:.0f} MB of files, {f['samples']} samples")
    for who in ("bench", "controller"):
        (r0, r1), (d0, d1), growth = f[f"{who}_rss_mb"], f[f"{who}_fds"], f[f"{who}_growth_mb"]
        if growth is None:
            print(f"  {who:10s}  no samples (run too short for the {who} to be seen)")
            continue
        ok = "ok" if growth < TARGET_GROWTH_MB else "OVER TARGET"
        fd_ok = "ok" if d1 <= d0 else "GROWS"
        print(f"  {who:10s}  RSS {r0:7.1f} MB at the start, {r1:7.1f} MB at the end: growth {growth:+.1f} MB "
              f"(target < {TARGET_GROWTH_MB:g} MB: {ok}); open fds {d0} -> {d1} ({fd_ok})")
    ba = f["bench_before_after"]
    print(f"  whole run   bench RSS {ba['rss_mb'][0]:.1f} -> {ba['rss_mb'][1]:.1f} MB, "
          f"open fds {ba['fds'][0]} -> {ba['fds'][1]} before/after")


if __name__ == "__main__":
    run(*(float(a) if i == 0 else a for i, a in enumerate(sys.argv[1:3])))
