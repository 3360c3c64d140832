"""The controller under test as a child process: started without a shell, always ended.

The process gets its own session (process group) so that everything it starts
ends with it; its stdout and stderr go to a log file in the run directory.
"""
from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import sys
from pathlib import Path
from typing import Callable, Sequence

from ..errors import BadInput


class ControllerProcessError(BadInput, RuntimeError):
    """The controller command could not be started."""


def die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that has the kernel SIGKILL the child when the bench dies (Linux
    ``PR_SET_PDEATHSIG``), so that even a SIGKILLed bench leaves no controller behind;
    None where the system has no such call.  The C function is looked up here, before the
    fork, so the child makes one foreign call and nothing else."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    pr_set_pdeathsig, sigkill = 1, int(signal.SIGKILL)
    return lambda: prctl(pr_set_pdeathsig, sigkill)


def kill_children(sig: int = signal.SIGKILL) -> list[int]:
    """Send ``sig`` to the process group of every child of this process (Linux ``/proc``: the
    controller has a session of its own); the pids signalled.  A second Ctrl-C ends them at once."""
    pids = []
    for task in Path(f"/proc/{os.getpid()}/task").glob("*/children"):
        try:
            pids += [int(pid) for pid in task.read_text().split()]
        except OSError:
            continue
    for pid in pids:
        try:
            os.killpg(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass
    return pids


def default_command() -> list[str]:
    """The paper's controller shipped with the bench."""
    return [sys.executable, "-m", "bench.controller"]


def parse_command(text: str) -> list[str] | None:
    """``"default"`` -> the bench's controller, ``"none"`` -> no process, else a command line (split, never run by a shell)."""
    if text == "none":
        return None
    if text == "default":
        return default_command()
    argv = shlex.split(text)
    if not argv:
        raise ControllerProcessError("the controller command line is empty")
    return argv


class ControllerProcess:
    """``with ControllerProcess(argv, bus_spec, log_path) as proc: ...`` (``--bus SPEC`` is appended)."""

    def __init__(self, argv: Sequence[str], bus_spec: str, log_path: Path, extra_args: Sequence[str] = ()):
        self.argv = [*argv, "--bus", bus_spec, *extra_args]
        self.log_path = Path(log_path)
        self.proc: subprocess.Popen | None = None
        self._log = None

    def start(self) -> "ControllerProcess":
        self._log = open(self.log_path, "ab", buffering=0)
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        try:
            self.proc = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT,
                                         start_new_session=True, env=env, preexec_fn=die_with_parent())
        except OSError as exc:
            self._log.close()
            raise ControllerProcessError(f"cannot start the controller {self.argv[0]!r}: {exc.strerror}") from None
        return self

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc else None

    def exit_code(self) -> int | None:
        """None while it runs, else its exit status."""
        return None if self.proc is None else self.proc.poll()

    def signal(self, sig: int) -> None:
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, grace_s: float = 2.0) -> int | None:
        """SIGTERM (after SIGCONT, in case it was frozen), then SIGKILL; always reaps the whole group."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.signal(signal.SIGCONT)
            self.signal(signal.SIGTERM)
            try:
                self.proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.signal(signal.SIGKILL)
                self.proc.wait()
        try:  # children the controller may have left in its group
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if self._log is not None:
            self._log.close()
            self._log = None
        return self.proc.returncode

    def __enter__(self) -> "ControllerProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
