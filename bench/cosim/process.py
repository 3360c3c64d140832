"""The controller under test as a child process: started without a shell, always ended.

The process gets its own session (process group) so that everything it starts
ends with it; its stdout and stderr go through a pipe to a log file in the run
directory, capped at ``log_max_bytes`` (``[run].controller_log_max_bytes``) with a
marker line where it was cut: a controller that prints without end cannot fill the disk.
"""
from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import sys
import threading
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
    """``"default"`` -> the bench's controller, ``"none"`` -> no process, else a command line
    (split, never run by a shell)."""
    if text == "none":
        return None
    if text == "default":
        return default_command()
    argv = shlex.split(text)
    if not argv:
        raise ControllerProcessError("the controller command line is empty")
    return argv


def copy_capped(source, log, max_bytes: int) -> None:
    """Copy ``source`` (the controller's output) to ``log`` until ``max_bytes``, then a marker line;
    read to the end whatever happens (a full disk too), so that the controller never blocks on it."""
    written, cut = 0, False
    try:
        while chunk := source.read1(65536):
            if cut:
                continue
            room = max_bytes - written
            try:
                log.write(chunk[:room])
                written += min(room, len(chunk))
                if len(chunk) > room:
                    cut = True
                    log.write(f"\n[bench: controller.log cut at {max_bytes} bytes "
                              "([run].controller_log_max_bytes); the rest of the output was discarded]\n".encode())
            except OSError:             # a full disk: the run reports it; keep draining the pipe
                cut = True
    finally:
        source.close()
        try:
            log.close()
        except OSError:
            pass


class ControllerProcess:
    """``with ControllerProcess(argv, bus_spec, log_path) as proc: ...`` (``--bus SPEC`` is appended)."""

    def __init__(self, argv: Sequence[str], bus_spec: str, log_path: Path, extra_args: Sequence[str] = (),
                 log_max_bytes: int = 64 * 2**20):
        self.argv = [*argv, "--bus", bus_spec, *extra_args]
        self.log_path = Path(log_path)
        self.log_max_bytes = int(log_max_bytes)
        self.proc: subprocess.Popen | None = None
        self._copier: threading.Thread | None = None
        self._asked = False                  # SIGTERM sent (ask_to_stop)

    def start(self) -> "ControllerProcess":
        log = open(self.log_path, "ab", buffering=0)
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        try:
            self.proc = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                         stderr=subprocess.STDOUT, start_new_session=True, env=env,
                                         preexec_fn=die_with_parent())
        except OSError as exc:
            log.close()
            raise ControllerProcessError(f"cannot start the controller {self.argv[0]!r}: {exc.strerror}") from None
        self._copier = threading.Thread(target=copy_capped, args=(self.proc.stdout, log, self.log_max_bytes),
                                        name="controller.log", daemon=True)
        self._copier.start()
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

    def ask_to_stop(self) -> None:
        """SIGTERM (after SIGCONT, in case it was frozen), once, without waiting: it exits while the
        bench closes its own files; :meth:`stop` then reaps it (a second SIGTERM could reach it in
        its interpreter's exit, where the default action would end it with -15)."""
        if not self._asked:
            self._asked = True
            self.signal(signal.SIGCONT)
            self.signal(signal.SIGTERM)

    def stop(self, grace_s: float = 2.0) -> int | None:
        """SIGTERM (after SIGCONT, in case it was frozen), then SIGKILL; always reaps the whole group."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.ask_to_stop()
            try:
                self.proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.signal(signal.SIGKILL)
                self.proc.wait()
        try:  # children the controller may have left in its group
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        if self._copier is not None:
            self._copier.join(5.0)      # EOF once the group is gone
            self._copier = None
        return self.proc.returncode

    def __enter__(self) -> "ControllerProcess":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
