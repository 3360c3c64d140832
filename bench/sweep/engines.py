"""Where the runs execute: a process pool on this machine, or a Dask distributed cluster.

Both give futures and a ``wait`` that returns the finished ones; the sweep
(see runner.py) submits, waits, and retries once a run whose worker was lost.
No scheduler, queue or RPC of our own: ``concurrent.futures`` and
``dask.distributed`` do that.
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
from typing import Any, Iterable

from .worker import Task, execute


def _init_worker() -> None:
    """A pool worker: Ctrl-C is for the sweep (which stops the pool); SIGTERM lets a run clean up.

    The kernel SIGKILLs the worker when the sweep dies (``PR_SET_PDEATHSIG``; the workers are
    spawned, children of the sweep), so a killed sweep leaves no worker running on (its run's
    controller dies with the worker the same way)."""
    from ..cosim.process import die_with_parent

    arm = die_with_parent()
    if arm is not None:
        arm()
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def terminate(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")
    signal.signal(signal.SIGTERM, terminate)


class LocalPool:
    """``workers`` processes on this machine (a run is one task; each starts its controller process)."""

    ships_files = False
    description = "local pool"

    def __init__(self, workers: int):
        self.workers = workers
        # spawn: each worker is our own child, so it dies with the sweep even when the sweep is
        # SIGKILLed (PR_SET_PDEATHSIG, _init_worker); a forkserver's workers are the fork server's
        # children, and the fork server outlives a killed sweep while they run
        self._context = multiprocessing.get_context("spawn")
        self._pool: cf.ProcessPoolExecutor | None = None
        self.description = f"local pool of {workers} processes"

    def __enter__(self) -> "LocalPool":
        self._start()
        return self

    def _start(self) -> None:
        self._pool = cf.ProcessPoolExecutor(self.workers, mp_context=self._context, initializer=_init_worker)

    def submit(self, task: Task) -> cf.Future:
        try:
            return self._pool.submit(execute, task)
        except cf.process.BrokenProcessPool:          # a worker died: a new pool for what is left
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._start()
            return self._pool.submit(execute, task)

    def call(self, fn, *args) -> cf.Future:
        """Any picklable top-level function on a worker (the sweep's tasks go through :meth:`submit`)."""
        return self._pool.submit(fn, *args)

    @staticmethod
    def wait(futures: Iterable[cf.Future], timeout: float) -> tuple[set, set]:
        done, pending = cf.wait(list(futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    @staticmethod
    def lost_worker(exc: BaseException) -> bool:
        return isinstance(exc, cf.process.BrokenProcessPool)

    def stop(self) -> None:
        """Cancel what has not started; end the running workers (SIGTERM: each run stops its controller)."""
        if self._pool is None:
            return
        children = multiprocessing.active_children()
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in children:
            if process.is_alive():
                process.terminate()
        for process in children:
            process.join(10.0)
            if process.is_alive():
                process.kill()
                process.join(5.0)
        self._pool = None

    def __exit__(self, *exc: Any) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None


class DaskCluster:
    """An existing scheduler (``tcp://HOST:PORT``), or ``local``: a LocalCluster on 127.0.0.1, no dashboard."""

    ships_files = True

    def __init__(self, address: str, workers: int):
        self.address, self.workers = address, workers
        self._cluster = self._client = None
        self._futures: list = []
        self.description = f"Dask cluster {address}"

    def __enter__(self) -> "DaskCluster":
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            from ..errors import BadInput
            raise BadInput("--cluster needs dask.distributed: pip install 'udrobot-bench[cluster]'") from None
        if self.address == "local":
            with dask.config.set({"distributed.scheduler.allowed-failures": 1}):   # a lost worker's run: once more
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             host="127.0.0.1", dashboard_address=None, silence_logs=40)
            self._client = Client(self._cluster)
            self.description = f"Dask LocalCluster of {self.workers} workers on 127.0.0.1"
        else:
            try:
                self._client = Client(self.address, timeout=30)
            except (OSError, TimeoutError, ValueError) as exc:
                from ..errors import BadInput
                raise BadInput(f"--cluster {self.address}: no Dask scheduler answers there ({exc})") from None
        return self

    def submit(self, task: Task):
        future = self._client.submit(execute, task, key=f"udrobot-run-{task.run_id}-{os.urandom(4).hex()}", pure=False)
        self._futures.append(future)
        return future

    def call(self, fn, *args):
        """Any picklable top-level function on a worker (the sweep's tasks go through :meth:`submit`)."""
        future = self._client.submit(fn, *args, pure=False)
        self._futures.append(future)
        return future

    @staticmethod
    def wait(futures: Iterable, timeout: float) -> tuple[set, set]:
        from distributed import wait
        try:
            done, pending = wait(list(futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), set(futures)
        return set(done), set(pending)

    @staticmethod
    def lost_worker(exc: BaseException) -> bool:
        from distributed.scheduler import KilledWorker
        from distributed.comm.core import CommClosedError
        return isinstance(exc, (KilledWorker, CommClosedError))

    def stop(self) -> None:
        if self._client is not None and self._futures:
            self._client.cancel(self._futures, force=True)
            self._futures = []

    def __exit__(self, *exc: Any) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None


def engine(cluster: str | None, workers: int) -> LocalPool | DaskCluster:
    """The engine of ``--cluster`` (None: the local pool)."""
    return LocalPool(workers) if cluster is None else DaskCluster(cluster, workers)
