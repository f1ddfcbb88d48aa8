"""Where batches of trajectories run: in-process threads, local processes, or a Dask cluster.

Every executor runs the same top-level task function on the same chunk arguments and hands
back the results in chunk order, so results never depend on where they were computed. Tasks
in worker processes run numba with one thread each: the processes are the parallelism. At most
``2 x workers`` chunks are in flight, so a long run holds few inputs in memory and an early
stop or Ctrl-C wastes little work.
"""

from __future__ import annotations

import gc
import logging
import multiprocessing
import os
import signal
import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import AbstractContextManager, contextmanager
from multiprocessing import forkserver, resource_tracker
from typing import Any

import numba

from robust_ascent.errors import ArgumentError, ExecutionError
from robust_ascent.interrupts import sigint_deferred

EXECUTORS: tuple[str, ...] = ("threads", "processes", "dask")
MAX_WORKERS = 1024
CONNECT_TIMEOUT_S = 10
WAIT_FOR_WORKERS_S = 30


def usable_cpus() -> int:
    """CPUs this process may run on (respects affinity masks and container limits)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore Ctrl-C in this process for a moment (main thread only); one that arrives
    meanwhile stays pending in this thread and is raised when the previous handler is back."""
    if (threading.current_thread() is not threading.main_thread()
            or not hasattr(signal, "pthread_sigmask")):  # pragma: no cover - not POSIX
        yield
        return
    previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    previous_handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGINT, previous_handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, previous_mask)


def worker_context() -> Any:
    """The multiprocessing context for worker processes: a fork server deaf to Ctrl-C.

    A terminal sends Ctrl-C to the whole process group. Workers that see it die mid-import or
    mid-task, each printing a traceback, and can leave the pool hung: only the parent should
    handle it, and stop them. A spawned child keeps an ignored SIGINT ignored across exec, and
    the fork server hands its own dispositions to every worker it forks, so the server is
    started, once, with SIGINT ignored; its workers ignore Ctrl-C from their first
    instruction. Forking from the single-threaded server, never from this process, keeps
    numba's thread pools safe (the reason plain 'fork' is not used).
    """
    context = multiprocessing.get_context("forkserver")
    if getattr(forkserver._forkserver, "_forkserver_pid", None) is None:
        context.set_forkserver_preload(["numpy", "numba"])
        with _sigint_ignored():
            _start_quiet_resource_tracker()
            forkserver.ensure_running()
    return context


def _start_quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker with its stderr on /dev/null.

    Each worker's numba creates a named lock when its threads start; a worker stopped by
    Ctrl-C cannot release it, and the tracker, which removes it, would warn of a "leaked
    semaphore" at exit. The removal is all that is needed; the warning is noise.
    """
    if getattr(resource_tracker._resource_tracker, "_fd", None) is not None:
        return
    saved = os.dup(2)
    quiet = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(quiet, 2)
        resource_tracker.ensure_running()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(quiet)


def _ignore_sigint() -> None:
    """Worker initialiser: ignore Ctrl-C even where the fork server was started elsewhere."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Executor(AbstractContextManager["Executor"]):
    """Runs ``task(*args, threads=...)`` per chunk; yields results in chunk order."""

    name = "threads"
    workers = 1

    def map_ordered(self, task: Callable[..., Any], chunks: Iterable[tuple[Any, ...]],
                    ) -> Iterator[Any]:
        raise NotImplementedError

    def __exit__(self, *exc: object) -> None:
        return None


class ThreadExecutor(Executor):
    """In-process: numba's threads parallelise each chunk over its trajectories."""

    def __init__(self, threads: int | None = None) -> None:
        available = int(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
        self.workers = min(threads, available) if threads else numba.get_num_threads()

    def map_ordered(self, task: Callable[..., Any], chunks: Iterable[tuple[Any, ...]],
                    ) -> Iterator[Any]:
        for args in chunks:
            yield task(*args, threads=self.workers)


class _Windowed(Executor):
    """Submits chunks to a pool, a bounded number at a time, and yields them in order."""

    def _submit(self, task: Callable[..., Any], args: tuple[Any, ...]) -> Any:
        raise NotImplementedError

    def map_ordered(self, task: Callable[..., Any], chunks: Iterable[tuple[Any, ...]],
                    ) -> Iterator[Any]:
        source = iter(chunks)
        pending: deque[Any] = deque()
        try:
            for args in source:
                pending.append(self._submit(task, args))
                if len(pending) >= 2 * self.workers:
                    break
            while pending:
                future = pending.popleft()
                try:
                    result = future.result()
                except Exception as exc:
                    raise ExecutionError(
                        f"a {self.name} worker failed: {type(exc).__name__}: {exc}") from None
                following = next(source, None)
                if following is not None:
                    pending.append(self._submit(task, following))
                yield result
        finally:
            self._abandon(pending)

    def _abandon(self, pending: Iterable[Any]) -> None:
        """The run stops early: drop the chunks not yet done."""
        for future in pending:
            future.cancel()


class ProcessExecutor(_Windowed):
    """Local worker processes, forked by a fork server (see worker_context)."""

    name = "processes"

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or usable_cpus()
        self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=worker_context(),
                                         initializer=_ignore_sigint)

    def _submit(self, task: Callable[..., Any], args: tuple[Any, ...]) -> Any:
        with sigint_deferred():  # the pool starts its workers lazily, in submit
            return self._pool.submit(task, *args, threads=1)

    def _abandon(self, pending: Iterable[Any]) -> None:
        # Nothing here: a cancelled future makes the pool's manager thread fail (CPython
        # 3.11's terminate_broken sets an exception on it) once __exit__ stops the workers;
        # shutdown(cancel_futures=True) drops what has not started.
        return None

    def __exit__(self, exc_type: object = None, *exc: object) -> None:
        if exc_type is not None:
            # Interrupted or failed: the chunks still running are of no use, so stop their
            # workers now rather than wait for them to finish.
            processes = list(getattr(self._pool, "_processes", {}).values())
            for process in processes:
                process.terminate()
            for process in processes:
                process.join(timeout=5)
        self._pool.shutdown(wait=True, cancel_futures=True)
        # Release the pool's queues (and their named semaphores) now, not at interpreter
        # exit, where the resource tracker would warn of them as leaked.

        del self._pool
        gc.collect()


class DaskExecutor(_Windowed):
    """A Dask cluster: an existing scheduler's address, or a LocalCluster for the run.

    The LocalCluster listens on the loopback interface only and starts ``workers`` worker
    processes of one thread each. For bitwise-identical results a remote cluster's workers
    need the same versions of robust-ascent, numpy, scipy and numba as the client.
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        self._cluster: Any = None
        self._client: Any = None
        try:
            self._connect(scheduler, workers)
        except (OSError, ValueError, TypeError, TimeoutError, RuntimeError) as exc:
            self.__exit__()
            where = f"scheduler {scheduler}" if scheduler else "a LocalCluster"
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ArgumentError("scheduler", f": cannot use {where}: {reason}") from None
        except KeyboardInterrupt:
            self.__exit__()  # close what was started before the Ctrl-C
            raise

    def _connect(self, scheduler: str | None, workers: int | None) -> None:
        # deferred: dask loads only for the dask executor
        import dask
        from dask.distributed import Client, LocalCluster

        if scheduler:
            self._client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
            self._client.wait_for_workers(1, timeout=WAIT_FOR_WORKERS_S)
        else:
            # The nannies fork their workers from the same fork server. Workers log only
            # critical errors: a task's failure reaches the client as an exception, and the
            # heartbeat errors a worker logs while the cluster closes are noise.
            worker_context()
            # a cluster half started cannot be closed cleanly: Ctrl-C waits for it (a
            # connection to a remote scheduler, below, stays interruptible)
            with sigint_deferred(), dask.config.set(
                    {"distributed.worker.multiprocessing-method": "forkserver"}):
                self._cluster = LocalCluster(
                    n_workers=workers or usable_cpus(), threads_per_worker=1, processes=True,
                    host="127.0.0.1", dashboard_address=None, silence_logs=logging.CRITICAL)
            self._client = Client(self._cluster)
        self.workers = len(self._client.scheduler_info().get("workers", {})) or 1

    def _submit(self, task: Callable[..., Any], args: tuple[Any, ...]) -> Any:
        return self._client.submit(task, *args, threads=1, pure=False)

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(name: str, workers: int | None = None, scheduler: str | None = None,
                  ) -> Executor:
    """An executor by name: 'threads', 'processes' or 'dask'."""
    if name not in EXECUTORS:
        raise ArgumentError("executor", f"{name}: choose one of {', '.join(EXECUTORS)}")
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise ArgumentError("workers", f"{workers}: must be within 1-{MAX_WORKERS}")
    if scheduler and name != "dask":
        raise ArgumentError("scheduler", "applies to {executor} dask only", ("executor",))
    if name == "threads":
        return ThreadExecutor(workers)
    if name == "processes":
        return ProcessExecutor(workers)
    return DaskExecutor(scheduler, workers)
